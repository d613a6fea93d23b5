//! A run's recorded frames on disk, and the rendering of a run folder.
//!
//! Layout in a run's output folder:
//! - `colony.pvd` and `vtk/frame_NNNNN.vtp`: the ParaView series (`run --vtk-every`);
//! - `frames/frame_NNNNN.mcf` and `frames/index.csv` (frame, file, time_min, cells, spheres):
//!   the compact states that `microcolony render` draws (`run --frames-every`);
//! - `render/top_NNNNN.png`, `render/side_NNNNN.png` and `render/top.mp4` or `render/top.gif`:
//!   what `render` draws.

use crate::frame::{Frame, Recorder};
use crate::movie::{self, Movie};
use crate::render::{self, Field, Style};
use crate::vtk::{self, Encoding};
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What [`write_recorded`] wrote.
#[derive(Clone, Debug, Default)]
pub struct Written {
    pub vtk_frames: usize,
    pub vtk_bytes: u64,
    pub state_frames: usize,
    pub state_bytes: u64,
    /// Wall time of capturing during the run and of writing the files (s).
    pub observe_s: f64,
    pub write_s: f64,
}

/// Writes the recorder's frames into `dir` (the run's output folder).
pub fn write_recorded(rec: &Recorder, dir: &Path, encoding: Encoding) -> Result<Written> {
    let started = Instant::now();
    let mut out = Written {
        observe_s: rec.observe_s,
        ..Written::default()
    };
    let vtk_frames: Vec<&Frame> = rec.frames.iter().filter(|f| f.1).map(|f| &f.0).collect();
    if !vtk_frames.is_empty() {
        let sub = dir.join("vtk");
        std::fs::create_dir_all(&sub)?;
        let mut entries = Vec::new();
        for (k, f) in vtk_frames.iter().enumerate() {
            let name = format!("frame_{k:05}.vtp");
            let path = sub.join(&name);
            let mut w = std::io::BufWriter::new(std::fs::File::create(&path)?);
            vtk::write_vtp(f, &mut w, encoding)?;
            std::io::Write::flush(&mut w)?;
            drop(w);
            out.vtk_bytes += std::fs::metadata(&path)?.len();
            entries.push((f.time_min, format!("vtk/{name}")));
        }
        let mut w = std::fs::File::create(dir.join("colony.pvd"))?;
        vtk::write_pvd(&entries, &mut w)?;
        out.vtk_frames = entries.len();
    }
    let state_frames: Vec<&Frame> = rec.frames.iter().filter(|f| f.2).map(|f| &f.0).collect();
    if !state_frames.is_empty() {
        let sub = dir.join("frames");
        std::fs::create_dir_all(&sub)?;
        let mut index = csv::Writer::from_path(sub.join("index.csv"))?;
        index.write_record(["frame", "file", "time_min", "cells", "spheres"])?;
        for (k, f) in state_frames.iter().enumerate() {
            let name = format!("frame_{k:05}.mcf");
            let path = sub.join(&name);
            f.save(&path)?;
            out.state_bytes += std::fs::metadata(&path)?.len();
            index.write_record([
                k.to_string(),
                name,
                f.time_min.to_string(),
                f.cells.len().to_string(),
                f.spheres().to_string(),
            ])?;
        }
        index.flush()?;
        out.state_frames = state_frames.len();
    }
    out.write_s = started.elapsed().as_secs_f64();
    Ok(out)
}

/// The frames of a run folder, in order (from `frames/index.csv`).
pub fn load_frames(run_dir: &Path) -> Result<Vec<Frame>> {
    let sub = run_dir.join("frames");
    let index = sub.join("index.csv");
    if !index.exists() {
        bail!(
            "{} has no saved frames ({} is missing): run with --frames-every MINUTES, e.g. `microcolony run --frames-every 5 --out {}`",
            run_dir.display(),
            index.display(),
            run_dir.display()
        );
    }
    let mut r = csv::Reader::from_path(&index)
        .with_context(|| format!("could not read {}", index.display()))?;
    let mut frames = Vec::new();
    for rec in r.records() {
        let rec = rec?;
        frames.push(Frame::load(&sub.join(&rec[1]))?);
    }
    if frames.is_empty() {
        bail!("{} lists no frames", index.display());
    }
    Ok(frames)
}

/// What [`render_run`] made.
#[derive(Clone, Debug)]
pub struct Rendered {
    pub dir: PathBuf,
    pub frames: usize,
    pub field: Field,
    pub movie: Option<Movie>,
    /// Wall time of drawing the views (s), without loading and without the movie.
    pub draw_s: f64,
    pub movie_s: f64,
}

/// Draws every saved frame of `run_dir` into `out` (top and side views), and the movie of the
/// top views unless `movie` is false.
pub fn render_run(
    run_dir: &Path,
    out: &Path,
    style: &Style,
    movie: bool,
    fps: u32,
    use_ffmpeg: bool,
) -> Result<Rendered> {
    let frames = load_frames(run_dir)?;
    std::fs::create_dir_all(out).with_context(|| format!("could not create {}", out.display()))?;
    let field = Field::of(&frames, style);
    let started = Instant::now();
    let mut tops = Vec::with_capacity(frames.len());
    for (k, f) in frames.iter().enumerate() {
        let top = render::top_view(f, &field, style)?;
        top.save(out.join(format!("top_{k:05}.png")))?;
        render::side_view(f, &field, style)?.save(out.join(format!("side_{k:05}.png")))?;
        tops.push(top);
    }
    let draw_s = started.elapsed().as_secs_f64();
    let started = Instant::now();
    let movie = if movie {
        Some(movie::write_movie(out, "top", &tops, fps, use_ffmpeg)?)
    } else {
        None
    };
    Ok(Rendered {
        dir: out.to_path_buf(),
        frames: frames.len(),
        field,
        movie,
        draw_s,
        movie_s: started.elapsed().as_secs_f64(),
    })
}
