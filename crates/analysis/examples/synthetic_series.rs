//! Render a synthetic growing colony as bright-field frames and analyse them
//! end to end, as a modeller or a new user would:
//! `cargo run -p microcolony-analysis --release --example synthetic_series -- OUT_DIR`.
//!
//! The colony's area grows as exp(0.035 t) until t = 20.5 min and as
//! exp(0.012 t) after, one frame a minute for 40 minutes. Frames go to
//! `OUT_DIR/frames`, the analysis (areas.csv, overlays, fit.json/png/svg) to
//! `OUT_DIR/analysis`.

use std::path::PathBuf;

use microcolony_analysis::{
    analyze_to_dir, render_colony, CellShape, FitOptions, ImageOptions, ImageSize, Polarity,
    RenderOptions, ThresholdMethod,
};

fn ring_colony(area: f64) -> Vec<Vec<[f64; 3]>> {
    let mut cells = vec![vec![[0.0, 0.0, 0.5]]];
    let mut rho = (area / std::f64::consts::PI).sqrt() - 0.5;
    while rho > 0.05 {
        let n = ((2.0 * std::f64::consts::PI * rho / 0.4).ceil() as usize).max(3);
        let ring: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let p = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
                [rho * p.cos(), rho * p.sin(), 0.5]
            })
            .collect();
        cells.extend(ring.chunks(8).map(|c| c.to_vec()));
        rho -= 0.9;
    }
    cells
}

fn main() {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "synthetic-out".into()),
    );
    let frames = out.join("frames");
    std::fs::create_dir_all(&frames).expect("create frames folder");
    for i in 0..40 {
        let t = i as f64;
        let ln = if t <= 20.5 {
            0.035 * t
        } else {
            0.035 * 20.5 + 0.012 * (t - 20.5)
        };
        let cells = ring_colony(150.0 * ln.exp());
        let shapes: Vec<CellShape> = cells
            .iter()
            .map(|c| CellShape {
                centres: c,
                radius: 0.5,
            })
            .collect();
        let opts = RenderOptions {
            pixel_size_um: 0.2,
            size: ImageSize::Fixed {
                width: 160,
                height: 160,
            },
            centre_um: Some([0.0, 0.0]),
            noise_sigma: 0.02,
            seed: i,
            ..Default::default()
        };
        render_colony(&shapes, &opts)
            .frame
            .save_png(&frames.join(format!("frame_{i:03}.png")))
            .expect("write frame");
    }
    // What `microcolony analyze images OUT_DIR/frames --pixel-size 0.2 --interval 1 --overlays
    // --out OUT_DIR/analysis` does, without the printing.
    let opts = ImageOptions {
        pixel_size_um: 0.2,
        interval: 1.0,
        threshold: ThresholdMethod::Otsu,
        polarity: Polarity::Auto,
    };
    let fit = FitOptions {
        bootstrap: 200,
        seed: 1,
    };
    match analyze_to_dir(&frames, &opts, &out.join("analysis"), true, &fit, "min") {
        Ok(report) => {
            if let Some(f) = &report.fit {
                println!(
                    "invasion time {:.2} min, doubling time {:.2} min",
                    f.invasion_time, f.doubling_time
                );
            }
            println!(
                "wrote {} file(s) to {}",
                report.written.len(),
                out.join("analysis").display()
            );
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
