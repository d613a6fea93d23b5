//! A movie of rendered frames: an MP4 (H.264) through `ffmpeg` when it is on the PATH,
//! otherwise an animated GIF (the `image` crate's encoder), and which one it was.

use anyhow::{Context, Result};
use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, RgbImage};
use std::path::{Path, PathBuf};
use std::process::Command;

/// What was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Movie {
    pub path: PathBuf,
    /// `"mp4"` or `"gif"`.
    pub kind: &'static str,
    /// Why a GIF when ffmpeg was wanted (or empty).
    pub note: String,
}

/// Whether `ffmpeg` runs.
pub fn ffmpeg_available() -> bool {
    Command::new("ffmpeg")
        .arg("-version")
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

/// The movie of `frames`, already saved as `<dir>/<stem>_NNNNN.png` (for ffmpeg), at `fps`.
/// `use_ffmpeg`: try ffmpeg first (MP4), else the GIF.
pub fn write_movie(
    dir: &Path,
    stem: &str,
    frames: &[RgbImage],
    fps: u32,
    use_ffmpeg: bool,
) -> Result<Movie> {
    let mut note = String::new();
    if use_ffmpeg {
        if ffmpeg_available() {
            let path = dir.join(format!("{stem}.mp4"));
            let out = Command::new("ffmpeg")
                .args(["-y", "-loglevel", "error", "-framerate"])
                .arg(fps.to_string())
                .arg("-i")
                .arg(dir.join(format!("{stem}_%05d.png")))
                // H.264 in yuv420p needs even sizes; most players need yuv420p.
                .args([
                    "-vf",
                    "pad=ceil(iw/2)*2:ceil(ih/2)*2:color=white",
                    "-pix_fmt",
                    "yuv420p",
                ])
                .arg(&path)
                .output()
                .context("could not start ffmpeg")?;
            if out.status.success() {
                return Ok(Movie {
                    path,
                    kind: "mp4",
                    note,
                });
            }
            note = format!(
                "ffmpeg failed ({}), so a GIF instead",
                String::from_utf8_lossy(&out.stderr).trim()
            );
        } else {
            note = "ffmpeg is not on the PATH, so a GIF instead".into();
        }
    }
    let path = dir.join(format!("{stem}.gif"));
    let file = std::fs::File::create(&path)
        .with_context(|| format!("could not create {}", path.display()))?;
    // Speed 10 of 1–30: NeuQuant quantisation good enough for flat colours, a fraction of a
    // second per frame.
    let mut enc = GifEncoder::new_with_speed(std::io::BufWriter::new(file), 10);
    enc.set_repeat(Repeat::Infinite)?;
    let delay = Delay::from_numer_denom_ms(1000, fps.max(1));
    for f in frames {
        let rgba = image::DynamicImage::ImageRgb8(f.clone()).into_rgba8();
        enc.encode_frame(image::Frame::from_parts(rgba, 0, 0, delay))?;
    }
    Ok(Movie {
        path,
        kind: "gif",
        note,
    })
}
