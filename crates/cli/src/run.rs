//! `microcolony run` and `microcolony config`.

use crate::checkpoint::{self, Checkpoint};
use crate::exit::{Interrupted, IoFailure, NumericalFailure};
use crate::{output, snapshot};
use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use microcolony::config::{Config, Founders, Preset, DOCS};
use microcolony::measure::{self, Invasion, Sample, SphereRow};
use microcolony::{Control, Observer, Simulation, StopReason};
use microcolony_analysis::{render_colony, CellShape, GrayFrame, ImageSize, RenderOptions};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum FoundersArg {
    One,
    Two,
}

#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// Starting point: `regularized` (default; decision 0016), `literal` (MODEL.md as written) or `overdamped` (experimental mass-free scheme; decision 0018).
    #[arg(long, value_parser = Preset::parse, value_name = "NAME")]
    pub preset: Option<Preset>,
    /// TOML configuration file (keys not given keep the preset's values; it may name a `preset`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override any configuration key, e.g. --set surface_friction.scheme=explicit (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Agarose concentration C_a (%wt).
    #[arg(long, value_name = "PERCENT", allow_negative_numbers = true, value_parser = crate::values::finite)]
    pub agarose: Option<f64>,
    /// Seed of the run.
    #[arg(long, allow_negative_numbers = true, value_parser = crate::values::seed)]
    pub seed: Option<u64>,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long, allow_negative_numbers = true, value_parser = crate::values::at_least_one)]
    pub threads: Option<usize>,
    /// One founder cell, or two colliding colonies.
    #[arg(long, value_enum)]
    pub founders: Option<FoundersArg>,
    /// Distance between the two founders (µm).
    #[arg(long, value_name = "UM", allow_negative_numbers = true, value_parser = crate::values::finite)]
    pub separation: Option<f64>,
    /// Stop when the colony has this many cells.
    #[arg(long, allow_negative_numbers = true, value_parser = crate::values::count)]
    pub max_cells: Option<usize>,
    /// Stop at this simulated time (min).
    #[arg(long, allow_negative_numbers = true, value_parser = crate::values::finite)]
    pub max_minutes: Option<f64>,
    /// Keep growing after the first invasion, up to a limit.
    #[arg(long)]
    pub continue_after_invasion: bool,
    /// Also render a synthetic bright-field frame every N simulated minutes into <out>/brightfield/.
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = crate::values::at_least_one64)]
    pub brightfield_every: Option<u64>,
    /// Pixel size of the bright-field frames (µm).
    #[arg(long, default_value_t = 0.2, allow_negative_numbers = true, value_parser = crate::values::pixel_size)]
    pub brightfield_pixel: f64,
    /// Width and height of the bright-field frames (px), centred on the founders.
    #[arg(long, default_value_t = 512, allow_negative_numbers = true, value_parser = crate::values::frame_side)]
    pub brightfield_size: u32,
    /// Gaussian blur of the frames (px).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true, value_parser = crate::values::non_negative)]
    pub brightfield_blur: f64,
    /// Additive noise of the frames (fraction of full scale).
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true, value_parser = crate::values::fraction)]
    pub brightfield_noise: f64,
    /// Also write a ParaView frame (VTK XML PolyData) every N simulated minutes and at the
    /// stop: <out>/vtk/frame_NNNNN.vtp and the time series <out>/colony.pvd (docs/paraview.md).
    #[arg(long, value_name = "MINUTES")]
    pub vtk_every: Option<f64>,
    /// Write the VTK arrays inline as base64 instead of appended raw binary (for strict readers).
    #[arg(long)]
    pub vtk_base64: bool,
    /// Also save a compact state every N simulated minutes and at the stop into <out>/frames/,
    /// for `microcolony render <out>`.
    #[arg(long, value_name = "MINUTES")]
    pub frames_every: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Loops over fewer spheres than this run on one thread (a test hook that forces the
    /// parallel paths on small systems; results never depend on it).
    #[arg(long, hide = true, value_name = "SPHERES")]
    pub serial_below: Option<usize>,
    /// Write a checkpoint every N simulated minutes into <out>/checkpoints/ (the last two are
    /// kept; SIGINT or SIGTERM always writes one); `microcolony resume <out>` goes on from it.
    #[arg(long, value_name = "MINUTES", allow_hyphen_values = true)]
    pub checkpoint_every: Option<f64>,
    /// Also write a checkpoint every N minutes of wall-clock time.
    #[arg(long, value_name = "MINUTES", allow_hyphen_values = true)]
    pub checkpoint_wall: Option<f64>,
    /// Clear an existing output folder of an earlier run first (without it, a folder that
    /// holds files is refused).
    #[arg(long)]
    pub force: bool,
    /// Acts as an interrupt right after this step (a test hook: the kill-and-resume tests stop
    /// runs at chosen steps, such as right after a division).
    #[arg(long, hide = true, value_name = "STEP")]
    pub interrupt_at_step: Option<u64>,
}

#[derive(Args, Debug, Clone)]
pub struct ResumeArgs {
    /// The output folder of the interrupted run (it holds checkpoints/).
    pub dir: PathBuf,
    /// Worker threads (default: all cores; results do not depend on it).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

impl Default for RunArgs {
    fn default() -> Self {
        Self {
            preset: None,
            config: None,
            set: Vec::new(),
            agarose: None,
            seed: None,
            out: PathBuf::from("out"),
            threads: None,
            founders: None,
            separation: None,
            max_cells: None,
            max_minutes: None,
            continue_after_invasion: false,
            brightfield_every: None,
            brightfield_pixel: 0.2,
            brightfield_size: 512,
            brightfield_blur: 1.0,
            brightfield_noise: 0.01,
            vtk_every: None,
            vtk_base64: false,
            frames_every: None,
            quiet: false,
            serial_below: None,
            checkpoint_every: None,
            checkpoint_wall: None,
            force: false,
            interrupt_at_step: None,
        }
    }
}

#[derive(Args, Debug, Clone)]
pub struct ConfigArgs {
    /// Print this preset instead of the default (`regularized` or `literal`).
    #[arg(long, value_parser = Preset::parse, value_name = "NAME")]
    pub preset: Option<Preset>,
}

/// Resolves the configuration: preset, then file, then --set, then the explicit flags.
pub fn resolve_config(args: &RunArgs) -> Result<Config> {
    let text = match &args.config {
        Some(path) => Some(std::fs::read_to_string(path).with_context(|| {
            format!("could not read the configuration file {}", path.display())
        })?),
        None => None,
    };
    let name = args.config.as_ref().map(|p| p.display().to_string());
    let file = name.as_deref().zip(text.as_deref());
    let mut config = Config::layered(args.preset, file, &args.set).map_err(anyhow::Error::msg)?;
    if let Some(c) = args.agarose {
        config.agarose.concentration = c;
    }
    if let Some(s) = args.seed {
        config.seed = s;
    }
    if let Some(f) = args.founders {
        config.start.founders = match f {
            FoundersArg::One => Founders::One,
            FoundersArg::Two => Founders::Two,
        };
    }
    if let Some(s) = args.separation {
        config.start.separation = s;
    }
    if let Some(m) = args.max_cells {
        config.run.max_cells = m;
    }
    if let Some(m) = args.max_minutes {
        config.run.max_minutes = m;
    }
    if args.continue_after_invasion {
        config.run.stop_at_invasion = false;
    }
    config.validate()?;
    Ok(config)
}

struct RunObserver {
    samples: Vec<Sample>,
    invasion_snapshot: Option<Vec<SphereRow>>,
    bar: ProgressBar,
    brightfield: Option<(u64, RenderOptions)>,
    frames: Vec<(f64, GrayFrame)>,
    checkpoints: Checkpoints,
    /// ParaView and render frames (--vtk-every, --frames-every).
    viz: microcolony_viz::Recorder,
}

/// When to write checkpoints, and what happened: the interrupt flag that SIGINT and SIGTERM
/// set, the periodic schedules, the last file written and the first error.
struct Checkpoints {
    dir: PathBuf,
    settings: checkpoint::Settings,
    interrupt: Arc<AtomicBool>,
    next_min: Option<f64>,
    next_wall: Option<Instant>,
    started: Instant,
    wall_before: f64,
    written: Option<PathBuf>,
    error: Option<anyhow::Error>,
    interrupt_at_step: Option<u64>,
}

impl RunObserver {
    /// The checkpoint of the run now; written atomically, the last two kept.
    fn write_checkpoint(&mut self, sim: &Simulation) -> Result<PathBuf> {
        let frames: Vec<checkpoint::FrameRef> = self
            .frames
            .iter()
            .map(|(t, f)| checkpoint::FrameRef {
                time_min: *t,
                width: f.width,
                height: f.height,
                bit_depth: f.bit_depth,
                data: &f.data,
            })
            .collect();
        let c = &self.checkpoints;
        let wall_s = c.wall_before + c.started.elapsed().as_secs_f64();
        let record = checkpoint::CheckpointRef {
            snapshot: &sim.snapshot(),
            samples: &self.samples,
            invasion_snapshot: self.invasion_snapshot.as_deref(),
            frames: &frames,
            viz: &self.viz,
            settings: &c.settings,
            next_checkpoint_min: c.next_min,
            wall_s,
        };
        checkpoint::write(&c.dir, &record)
    }
}

impl Observer for RunObserver {
    fn on_sample(&mut self, sim: &Simulation, s: &Sample) {
        if let Some((every, opts)) = &self.brightfield {
            if (self.samples.len() as u64).is_multiple_of(*every) {
                let st = &sim.state;
                let centres: Vec<[f64; 3]> = (0..st.spheres())
                    .map(|i| [st.x[i], st.y[i], st.z[i]])
                    .collect();
                let a = sim.config.sphere_radius();
                let shapes: Vec<CellShape> = (0..st.cells())
                    .map(|c| CellShape {
                        centres: &centres[st.range(c)],
                        radius: a,
                    })
                    .collect();
                let mut o = *opts;
                o.seed = opts.seed.wrapping_add(self.frames.len() as u64);
                self.frames
                    .push((s.time_min, render_colony(&shapes, &o).frame));
            }
        }
        self.viz.on_sample(sim);
        self.bar.set_position(s.time_min.floor() as u64);
        self.bar
            .set_message(format!("{} cells, {} spheres", s.cells, s.spheres));
        self.samples.push(s.clone());
    }

    fn on_invasion(&mut self, sim: &Simulation, inv: &Invasion) {
        self.invasion_snapshot = Some(measure::snapshot(sim));
        self.bar.println(format!(
            "invasion at {:.1} min with {} cells (d_inv = {:.2})",
            inv.t_inv_min, inv.cells, inv.d_inv
        ));
    }

    fn after_step(&mut self, sim: &Simulation) -> Control {
        let c = &mut self.checkpoints;
        let interrupted =
            c.interrupt.load(Ordering::Relaxed) || c.interrupt_at_step == Some(sim.step_count);
        let mut due = interrupted;
        if let (Some(next), Some(every)) = (c.next_min, c.settings.checkpoint_every_min) {
            if sim.minutes() >= next {
                due = true;
                // The schedule is in simulated minutes from the start, whatever the resumes.
                let mut n = next;
                while n <= sim.minutes() {
                    n += every;
                }
                c.next_min = Some(n);
            }
        }
        // (Reading the clock every step costs about 20 ns, a small colony's step 10 µs.)
        if let (Some(at), Some(every)) = (c.next_wall, c.settings.checkpoint_wall_min) {
            if Instant::now() >= at {
                due = true;
                c.next_wall = Some(Instant::now() + Duration::from_secs_f64(60.0 * every));
            }
        }
        if !due {
            return Control::Continue;
        }
        match self.write_checkpoint(sim) {
            Ok(path) => self.checkpoints.written = Some(path),
            Err(e) => {
                self.checkpoints.error = Some(e);
                return Control::Stop;
            }
        }
        if interrupted {
            Control::Stop
        } else {
            Control::Continue
        }
    }
}

/// The run's settings that are not configuration keys, checked.
fn settings_of(args: &RunArgs) -> Result<checkpoint::Settings> {
    for (flag, v) in [
        ("--checkpoint-every", args.checkpoint_every),
        ("--checkpoint-wall", args.checkpoint_wall),
    ] {
        if let Some(m) = v {
            if !(m.is_finite() && m > 0.0) {
                bail!("{flag} must be a positive number of minutes, not {m}");
            }
        }
    }
    Ok(checkpoint::Settings {
        brightfield_every: args.brightfield_every,
        brightfield_pixel: args.brightfield_pixel,
        brightfield_size: args.brightfield_size,
        brightfield_blur: args.brightfield_blur,
        brightfield_noise: args.brightfield_noise,
        checkpoint_every_min: args.checkpoint_every,
        checkpoint_wall_min: args.checkpoint_wall,
        serial_below: args.serial_below,
        vtk_every: args.vtk_every,
        vtk_base64: args.vtk_base64,
        frames_every: args.frames_every,
    })
}

/// The worker threads asked for (default: all cores).
fn threads_of(threads: Option<usize>) -> Result<usize> {
    let threads = threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    if threads == 0 {
        bail!("--threads must be at least 1");
    }
    Ok(threads)
}

/// What a run carries besides the simulation (empty at the start, a checkpoint's on resume).
struct Carried {
    samples: Vec<Sample>,
    invasion_snapshot: Option<Vec<SphereRow>>,
    frames: Vec<(f64, GrayFrame)>,
    settings: checkpoint::Settings,
    next_checkpoint_min: Option<f64>,
    wall_before: f64,
    /// The ParaView and render frames recorded so far.
    viz: microcolony_viz::Recorder,
}

pub fn run(args: &RunArgs) -> Result<()> {
    let config = resolve_config(args)?;
    let settings = settings_of(args)?;
    let threads = threads_of(args.threads)?;
    let mode = if args.force {
        output::Mode::Force
    } else {
        output::Mode::Fresh
    };
    let viz = crate::render::recorder(
        settings.vtk_every,
        settings.frames_every,
        settings.vtk_base64,
    )?;
    // Before any simulation: an output folder that cannot be used stops here.
    output::prepare(&args.out, mode)?;
    let sim = Simulation::new(config)?;
    let carried = Carried {
        samples: Vec::new(),
        invasion_snapshot: None,
        frames: Vec::new(),
        next_checkpoint_min: settings.checkpoint_every_min,
        viz,
        settings,
        wall_before: 0.0,
    };
    go_on(
        &args.out,
        sim,
        carried,
        threads,
        args.quiet,
        args.interrupt_at_step,
    )
}

/// `microcolony resume DIR`: the newest usable checkpoint of DIR, run on to the end.
pub fn resume(args: &ResumeArgs) -> Result<()> {
    let threads = threads_of(args.threads)?;
    output::prepare(&args.dir, output::Mode::Resume)?;
    let (path, (sim, c)) = checkpoint::newest(
        &args.dir,
        |c| {
            let Checkpoint {
                snapshot,
                samples,
                invasion_snapshot,
                frames,
                settings,
                next_checkpoint_min,
                wall_s,
                viz,
            } = c;
            let sim = Simulation::restore(snapshot)
                .map_err(|e| format!("its state cannot be restored: {e}"))?;
            let frames = frames
                .into_iter()
                .map(|f| {
                    let frame = GrayFrame {
                        width: f.width,
                        height: f.height,
                        bit_depth: f.bit_depth,
                        data: f.data,
                    };
                    (f.time_min, frame)
                })
                .collect();
            let carried = Carried {
                samples,
                invasion_snapshot,
                frames,
                settings,
                next_checkpoint_min,
                wall_before: wall_s,
                viz,
            };
            Ok((sim, carried))
        },
        |warning| eprintln!("warning: {warning}"),
    )?;
    eprintln!(
        "resuming from {} (t = {:.2} min, {} cells, step {})",
        path.display(),
        sim.minutes(),
        sim.state.cells(),
        sim.step_count
    );
    go_on(&args.dir, sim, c, threads, args.quiet, None)
}

/// Runs `sim` on to its end with what the run carried so far, writing checkpoints as asked
/// and one on SIGINT or SIGTERM (then exit status 130); then the results into `out`.
fn go_on(
    out: &Path,
    mut sim: Simulation,
    carried: Carried,
    threads: usize,
    quiet: bool,
    interrupt_at_step: Option<u64>,
) -> Result<()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("could not start the worker threads")?;
    let config = sim.config.clone();
    let settings = carried.settings.clone();
    // Test hook: force the parallel code paths on small systems (results never depend on it).
    if let Some(n) = settings.serial_below {
        sim.set_execution(microcolony::Execution {
            serial_below: n,
            chunk: 8,
            ..Default::default()
        });
    }
    let bar = progress_bar(quiet, &config);
    bar.set_position(sim.minutes().floor() as u64);
    let brightfield = brightfield_options(&settings, &sim, config.seed)?;
    let interrupt = interrupt_flag()?;
    let started = Instant::now();
    let mut obs = RunObserver {
        samples: carried.samples,
        invasion_snapshot: carried.invasion_snapshot,
        bar,
        brightfield,
        frames: carried.frames,
        checkpoints: Checkpoints {
            dir: out.to_path_buf(),
            next_wall: settings
                .checkpoint_wall_min
                .map(|m| started + Duration::from_secs_f64(60.0 * m)),
            settings: settings.clone(),
            interrupt,
            next_min: carried.next_checkpoint_min,
            started,
            wall_before: carried.wall_before,
            written: None,
            error: None,
            interrupt_at_step,
        },
        viz: carried.viz,
    };
    let outcome = pool.install(|| sim.run(&mut obs));
    let wall = carried.wall_before + started.elapsed().as_secs_f64();
    obs.bar.finish_and_clear();
    if let Some(e) = obs.checkpoints.error.take() {
        return Err(e.context(IoFailure(format!(
            "the run stopped at t = {:.2} min: a checkpoint could not be written into {}",
            sim.minutes(),
            out.join(checkpoint::FOLDER).display()
        ))));
    }
    if outcome.stop == StopReason::Interrupted {
        let path = obs.checkpoints.written.as_deref().unwrap_or(out);
        return Err(Interrupted(format!(
            "interrupted at t = {:.2} min with {} cells; the checkpoint {} holds the run: `microcolony resume {}` continues it bit for bit",
            sim.minutes(),
            sim.state.cells(),
            path.display(),
            out.display()
        ))
        .into());
    }
    obs.viz.finish(&sim);
    let snapshot = obs
        .invasion_snapshot
        .take()
        .unwrap_or_else(|| measure::snapshot(&sim));
    let summary = output::Summary::new(&sim, &outcome, &obs.samples, wall, threads);
    let frames = std::mem::take(&mut obs.frames);
    // Positions that are not finite, or flung far out, cannot be drawn.
    let drawable = snapshot::drawable_frame(&snapshot, sim.config.sphere_radius()).is_some();
    let pixel = settings.brightfield_pixel;
    let mut viz_written = None;
    output::write_all(out, &summary, &obs.samples, &snapshot, |dir| {
        viz_written = Some(crate::render::write_recorded(
            &obs.viz,
            dir,
            settings.vtk_base64,
        )?);
        if drawable {
            snapshot::colony_png(
                &dir.join("colony.png"),
                &snapshot,
                &sim,
                outcome.invasion.as_ref(),
            )?;
        }
        if !frames.is_empty() {
            write_frames(&dir.join("brightfield"), &frames, pixel)?;
        }
        if let Some(good) = &outcome.last_good {
            write_last_good(&dir.join("last_good_cells.csv"), good)?;
        }
        Ok(())
    })
    .map_err(|e| {
        e.context(IoFailure(format!(
            "the results could not be written into {}",
            out.display()
        )))
    })?;
    // The run is complete: its checkpoints have served.
    let folder = out.join(checkpoint::FOLDER);
    if folder.exists() {
        std::fs::remove_dir_all(&folder).map_err(|e| {
            anyhow::Error::new(e).context(IoFailure(format!(
                "the run is complete, but its checkpoints {} could not be removed",
                folder.display()
            )))
        })?;
    }
    println!("{}", summary.readable());
    println!(
        "wrote {}/summary.json, timeseries.csv, cells.csv{}",
        out.display(),
        if drawable { ", colony.png" } else { "" }
    );
    if let Some(w) = &viz_written {
        crate::render::report_written(out, w);
    }
    if let Some(f) = &outcome.failure {
        return Err(NumericalFailure(f.message()).into());
    }
    Ok(())
}

/// A flag that SIGINT and SIGTERM set (the run loop writes a checkpoint and stops at the next
/// step); a second signal ends the program at once with status 130.
fn interrupt_flag() -> Result<Arc<AtomicBool>> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register_conditional_shutdown(
            sig,
            crate::exit::INTERRUPTED,
            flag.clone(),
        )
        .and_then(|_| signal_hook::flag::register(sig, flag.clone()))
        .context("could not install the interrupt handler")?;
    }
    Ok(flag)
}

/// The progress bar over simulated minutes (hidden with --quiet).
fn progress_bar(quiet: bool, config: &Config) -> ProgressBar {
    if quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(config.run.max_minutes.ceil() as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} simulated min (limit) · {msg} · ETA to the limit {eta}",
            )
            .expect("valid template"),
        );
        b
    }
}

/// The bright-field frames' interval and rendering, centred on the founders (--brightfield-*).
fn brightfield_options(
    args: &checkpoint::Settings,
    sim: &Simulation,
    seed: u64,
) -> Result<Option<(u64, RenderOptions)>> {
    Ok(match args.brightfield_every {
        Some(0) => {
            bail!("--brightfield-every must be at least 1 (simulated minutes between frames)")
        }
        Some(n) => {
            let (cx, cy) = centre_of_founders(sim);
            Some((
                n,
                RenderOptions {
                    pixel_size_um: args.brightfield_pixel,
                    size: ImageSize::Fixed {
                        width: args.brightfield_size,
                        height: args.brightfield_size,
                    },
                    centre_um: Some([cx, cy]),
                    blur_sigma_px: args.brightfield_blur,
                    noise_sigma: args.brightfield_noise,
                    seed,
                    ..RenderOptions::default()
                },
            ))
        }
        None => None,
    })
}

/// A numerical failure's last sampled state within bounds, as cells.csv with its time and
/// cell count on every row (so that the file says which state it is).
fn write_last_good(path: &std::path::Path, good: &microcolony::run::LastGood) -> Result<()> {
    let mut w = csv::Writer::from_path(path)?;
    w.write_record([
        "time_min",
        "cells",
        "cell_id",
        "sphere",
        "x",
        "y",
        "z",
        "gap",
        "peripheral",
    ])?;
    for r in &good.rows {
        w.write_record([
            good.time_min.to_string(),
            good.cells.to_string(),
            r.cell_id.to_string(),
            r.sphere.to_string(),
            r.x.to_string(),
            r.y.to_string(),
            r.z.to_string(),
            r.gap.to_string(),
            r.peripheral.to_string(),
        ])?;
    }
    w.flush()?;
    Ok(())
}

/// The bright-field frames and their index, brightfield/frames.csv.
fn write_frames(bf: &std::path::Path, frames: &[(f64, GrayFrame)], pixel: f64) -> Result<()> {
    std::fs::create_dir_all(bf)?;
    let mut index = csv::Writer::from_path(bf.join("frames.csv"))?;
    index.write_record(["frame", "file", "time_min", "pixel_size_um"])?;
    for (k, (t, frame)) in frames.iter().enumerate() {
        let name = format!("frame_{k:05}.png");
        frame.save_png(&bf.join(&name))?;
        index.write_record([k.to_string(), name, format!("{t}"), format!("{pixel}")])?;
    }
    index.flush()?;
    Ok(())
}

fn centre_of_founders(sim: &Simulation) -> (f64, f64) {
    let f = &sim.founder_positions;
    let n = f.len() as f64;
    (
        f.iter().map(|p| p.0).sum::<f64>() / n,
        f.iter().map(|p| p.1).sum::<f64>() / n,
    )
}

pub fn print_config(args: &ConfigArgs) -> Result<()> {
    print!(
        "{}",
        documented_config(args.preset.unwrap_or(Preset::Regularized))
    );
    Ok(())
}

/// A preset as TOML with a comment (unit, meaning) on every key.
pub fn documented_config(preset: Preset) -> String {
    let value = toml::Value::try_from(preset.config()).expect("serialises");
    let table = value.as_table().expect("a table");
    let doc = |key: &str| {
        DOCS.iter()
            .find(|d| d.0 == key)
            .map(|d| format!("[{}] {}", d.1, d.2))
            .unwrap_or_default()
    };
    let about = match preset {
        Preset::Regularized => "the default: the paper's model (Grant et al. 2014, MODEL.md) with its low-speed surface friction a capped viscous law (docs/decisions/0016)",
        Preset::Literal => "MODEL.md read literally (Coulomb stick on the surfaces; a lone cell is crushed at the small-colony loads, docs/decisions/0016)",
        Preset::Overdamped => "the default's laws in the mass-free limit: backward Euler with an adaptive step, the cell–cell stick regularised below a creep speed, a neighbour skin of 0.8 µm that bounds the jumps' substeps (docs/decisions/0018, 0029)",
    };
    let mut out = format!(
        "# microcolony configuration, preset `{}`: {about}.\n# Units: µm, h, kPa; forces nN. Every key may be given in a --config file or with --set key=value.\npreset = \"{}\"  # [-] starting point (regularized|literal|overdamped); every key below overrides it\n\n",
        microcolony::config::name(&preset),
        microcolony::config::name(&preset),
    );
    for (k, v) in table {
        if !v.is_table() {
            out.push_str(&format!("{k} = {v}  # {}\n", doc(k)));
        }
    }
    for (section, v) in table {
        if let Some(t) = v.as_table() {
            out.push_str(&format!("\n[{section}]\n"));
            for (k, val) in t {
                out.push_str(&format!(
                    "{k} = {val}  # {}\n",
                    doc(&format!("{section}.{k}"))
                ));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn documented_config_parses_back_to_its_preset() {
        for p in Preset::ALL {
            let text = documented_config(p);
            assert_eq!(Config::from_toml_str(&text).unwrap(), p.config());
            for line in text.lines().filter(|l| l.contains(" = ")) {
                assert!(line.contains("# ["), "undocumented line: {line}");
            }
        }
    }
}
