//! `microcolony run` and `microcolony config`.

use crate::{output, snapshot};
use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use microcolony::config::{Config, Founders, Preset, DOCS};
use microcolony::measure::{Invasion, Sample};
use microcolony::{Observer, Simulation};
use microcolony_analysis::{render_colony, CellShape, GrayFrame, ImageSize, RenderOptions};
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum FoundersArg {
    One,
    Two,
}

#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// Starting point: `regularized` (default; decision 0016) or `literal` (MODEL.md as written).
    #[arg(long, value_parser = Preset::parse, value_name = "NAME")]
    pub preset: Option<Preset>,
    /// TOML configuration file (keys not given keep the preset's values; it may name a `preset`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override any configuration key, e.g. --set surface_friction.scheme=explicit (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Agarose concentration C_a (%wt).
    #[arg(long, value_name = "PERCENT")]
    pub agarose: Option<f64>,
    /// Seed of the run.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output folder.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// One founder cell, or two colliding colonies.
    #[arg(long, value_enum)]
    pub founders: Option<FoundersArg>,
    /// Distance between the two founders (µm).
    #[arg(long, value_name = "UM")]
    pub separation: Option<f64>,
    /// Stop when the colony has this many cells.
    #[arg(long)]
    pub max_cells: Option<usize>,
    /// Stop at this simulated time (min).
    #[arg(long)]
    pub max_minutes: Option<f64>,
    /// Keep growing after the first invasion, up to a limit.
    #[arg(long)]
    pub continue_after_invasion: bool,
    /// Also render a synthetic bright-field frame every N simulated minutes into <out>/brightfield/.
    #[arg(long, value_name = "N")]
    pub brightfield_every: Option<u64>,
    /// Pixel size of the bright-field frames (µm).
    #[arg(long, default_value_t = 0.2)]
    pub brightfield_pixel: f64,
    /// Width and height of the bright-field frames (px), centred on the founders.
    #[arg(long, default_value_t = 512)]
    pub brightfield_size: u32,
    /// Gaussian blur of the frames (px).
    #[arg(long, default_value_t = 1.0)]
    pub brightfield_blur: f64,
    /// Additive noise of the frames (fraction of full scale).
    #[arg(long, default_value_t = 0.01)]
    pub brightfield_noise: f64,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Loops over fewer spheres than this run on one thread (a test hook that forces the
    /// parallel paths on small systems; results never depend on it).
    #[arg(long, hide = true, value_name = "SPHERES")]
    pub serial_below: Option<usize>,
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
            quiet: false,
            serial_below: None,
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

/// What the command line adds to the driver's run: the progress bar and the bright-field frames.
struct RunObserver {
    /// Samples seen so far (the bright-field frames are every N-th).
    seen: u64,
    bar: ProgressBar,
    brightfield: Option<(u64, RenderOptions)>,
    frames: Vec<(f64, GrayFrame)>,
}

impl Observer for RunObserver {
    fn on_sample(&mut self, sim: &Simulation, s: &Sample) {
        if let Some((every, opts)) = &self.brightfield {
            if self.seen.is_multiple_of(*every) {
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
        self.bar.set_position(s.time_min.floor() as u64);
        self.bar
            .set_message(format!("{} cells, {} spheres", s.cells, s.spheres));
        self.seen += 1;
    }

    fn on_invasion(&mut self, _sim: &Simulation, inv: &Invasion) {
        self.bar.println(format!(
            "invasion at {:.1} min with {} cells (d_inv = {:.2})",
            inv.t_inv_min, inv.cells, inv.d_inv
        ));
    }
}

pub fn run(args: &RunArgs) -> Result<()> {
    let config = resolve_config(args)?;
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    if threads == 0 {
        bail!("--threads must be at least 1");
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("could not start the worker threads")?;
    let mut sim = Simulation::new(config.clone())?;
    // Test hook: force the parallel code paths on small systems (results never depend on it).
    if let Some(n) = args.serial_below {
        sim.set_execution(microcolony::Execution {
            serial_below: n,
            chunk: 8,
            ..Default::default()
        });
    }
    let bar = progress_bar(args, &config);
    let brightfield = brightfield_options(args, &sim, config.seed)?;
    let mut obs = RunObserver {
        seen: 0,
        bar,
        brightfield,
        frames: Vec::new(),
    };
    let run = pool.install(|| microcolony_driver::run(&mut sim, threads, &mut obs));
    obs.bar.finish_and_clear();
    let (outcome, samples, snapshot, summary) =
        (run.outcome, run.samples, run.snapshot, run.summary);
    let frames = std::mem::take(&mut obs.frames);
    // Positions that are not finite cannot be drawn.
    let drawable = snapshot
        .iter()
        .all(|r| r.x.is_finite() && r.y.is_finite() && r.z.is_finite());
    output::write_all(&args.out, &summary, &samples, &snapshot, |dir| {
        if drawable {
            snapshot::colony_png(
                &dir.join("colony.png"),
                &snapshot,
                &sim,
                outcome.invasion.as_ref(),
            )?;
        }
        if !frames.is_empty() {
            write_frames(&dir.join("brightfield"), &frames, args.brightfield_pixel)?;
        }
        Ok(())
    })?;
    println!("{}", summary.readable());
    println!(
        "wrote {}/summary.json, timeseries.csv, cells.csv{}",
        args.out.display(),
        if drawable { ", colony.png" } else { "" }
    );
    if let Some(f) = &outcome.failure {
        return Err(NumericalFailure(f.message()).into());
    }
    Ok(())
}

/// The progress bar over simulated minutes (hidden with --quiet).
fn progress_bar(args: &RunArgs, config: &Config) -> ProgressBar {
    if args.quiet {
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
    args: &RunArgs,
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

/// A run that stopped as a numerical failure: `main` exits with [`NumericalFailure::EXIT`].
#[derive(Debug)]
pub struct NumericalFailure(pub String);

impl NumericalFailure {
    /// The exit status of a numerical failure (2 is a usage or input error).
    pub const EXIT: i32 = 3;
}

impl std::fmt::Display for NumericalFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

impl std::error::Error for NumericalFailure {}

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
    };
    let mut out = format!(
        "# microcolony configuration, preset `{}`: {about}.\n# Units: µm, h, kPa; forces nN. Every key may be given in a --config file or with --set key=value.\npreset = \"{}\"  # [-] starting point (regularized|literal); every key below overrides it\n\n",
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
