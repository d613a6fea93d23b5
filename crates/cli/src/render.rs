//! `microcolony render` and the run's ParaView and frame outputs (`run --vtk-every`,
//! `run --frames-every`); the work is in the `microcolony-viz` crate.

use anyhow::{bail, Result};
use clap::Args;
use microcolony_viz::render::{Colour, Style};
use microcolony_viz::vtk::Encoding;
use microcolony_viz::{Recorder, Written};
use std::path::{Path, PathBuf};

#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// A run's output folder with saved frames (`microcolony run --frames-every MINUTES`).
    pub dir: PathBuf,
    /// Colour the cells by height, age, lineage, orientation or load (vertical agarose load).
    #[arg(long, default_value = "height", value_parser = Colour::parse)]
    pub colour: Colour,
    /// Side view: multiply heights above the glass by this (the spheres keep their size).
    #[arg(long, default_value_t = 5.0, value_name = "FACTOR")]
    pub exaggerate: f64,
    /// Width and height of the top view's field (px).
    #[arg(long, default_value_t = 720, value_name = "PX")]
    pub size: u32,
    /// Frames per second of the movie.
    #[arg(long, default_value_t = 8)]
    pub fps: u32,
    /// Only the PNGs, no movie.
    #[arg(long)]
    pub no_movie: bool,
    /// A GIF even when ffmpeg is on the PATH.
    #[arg(long)]
    pub gif: bool,
    /// Output folder (default: DIR/render).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// A positive, finite number of simulated minutes, or a sentence saying what to give.
fn interval(flag: &str, v: Option<f64>) -> Result<Option<f64>> {
    match v {
        Some(m) if !(m.is_finite() && m > 0.0) => bail!(
            "{flag} must be a positive number of simulated minutes between frames (got {m}); e.g. {flag} 5"
        ),
        _ => Ok(v),
    }
}

/// The recorder of a run's frames, from its flags.
pub fn recorder(
    vtk_every: Option<f64>,
    frames_every: Option<f64>,
    vtk_base64: bool,
) -> Result<Recorder> {
    let vtk = interval("--vtk-every", vtk_every)?;
    let frames = interval("--frames-every", frames_every)?;
    if vtk_base64 && vtk.is_none() {
        bail!("--vtk-base64 chooses how the VTK files are written: give --vtk-every MINUTES too");
    }
    Ok(Recorder::new(vtk, frames))
}

/// Writes the recorded frames into the run's (temporary) output folder.
pub fn write_recorded(rec: &Recorder, dir: &Path, base64: bool) -> Result<Written> {
    let enc = if base64 {
        Encoding::Base64
    } else {
        Encoding::Appended
    };
    microcolony_viz::write_recorded(rec, dir, enc)
}

/// One line per series written.
pub fn report_written(out: &Path, w: &Written) {
    let mb = |b: u64| b as f64 / 1e6;
    if w.vtk_frames > 0 {
        println!(
            "wrote {}/colony.pvd and {} VTK frames in vtk/ ({:.2} MB; open colony.pvd in ParaView)",
            out.display(),
            w.vtk_frames,
            mb(w.vtk_bytes)
        );
    }
    if w.state_frames > 0 {
        println!(
            "wrote {} frames in {}/frames/ ({:.2} MB; draw them with `microcolony render {}`)",
            w.state_frames,
            out.display(),
            mb(w.state_bytes),
            out.display()
        );
    }
    if w.vtk_frames + w.state_frames > 0 {
        println!(
            "frames cost {:.3} s capturing during the run and {:.3} s writing",
            w.observe_s, w.write_s
        );
    }
}

pub fn render(args: &RenderArgs) -> Result<()> {
    if !(args.exaggerate.is_finite() && args.exaggerate > 0.0) {
        bail!(
            "--exaggerate must be a positive factor (got {}); 1 draws true heights",
            args.exaggerate
        );
    }
    if args.size < 64 {
        bail!(
            "--size must be at least 64 px (got {}); the default is 720",
            args.size
        );
    }
    if args.fps == 0 {
        bail!("--fps must be at least 1");
    }
    let style = Style {
        colour: args.colour,
        exaggeration: args.exaggerate,
        field_px: args.size,
    };
    let out = args.out.clone().unwrap_or_else(|| args.dir.join("render"));
    let r =
        microcolony_viz::render_run(&args.dir, &out, &style, !args.no_movie, args.fps, !args.gif)?;
    println!(
        "rendered {} frames into {} (top_NNNNN.png, side_NNNNN.png; colour: {}, heights × {} in the side view, {:.3} µm per pixel) in {:.2} s ({:.3} s per frame)",
        r.frames,
        out.display(),
        args.colour.name(),
        args.exaggerate,
        r.field.pixel,
        r.draw_s,
        r.draw_s / r.frames as f64
    );
    if let Some(m) = &r.movie {
        let what = if m.kind == "mp4" {
            "an MP4 through ffmpeg"
        } else {
            "an animated GIF"
        };
        let note = if m.note.is_empty() {
            String::new()
        } else {
            format!("; {}", m.note)
        };
        println!(
            "movie: {} ({what}{note}), {:.2} s",
            m.path.display(),
            r.movie_s
        );
    }
    Ok(())
}
