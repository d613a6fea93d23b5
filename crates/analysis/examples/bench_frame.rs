//! Time the per-frame image analysis on 1024x1024 frames:
//! `cargo run -p microcolony-analysis --release --example bench_frame`.
//!
//! Renders one synthetic colony (about 80 µm across at 0.1 µm/px), saves it
//! as 8- and 16-bit PNG and 16-bit TIFF, then times decode, Otsu threshold,
//! segmentation and measurement, separately and together.

use std::time::Instant;

use microcolony_analysis::images::{measure_frame, overlay, read_frame};
use microcolony_analysis::threshold::{otsu_level, resolve_polarity};
use microcolony_analysis::{render_colony, CellShape, ImageSize, Polarity, RenderOptions};

fn ring_colony(radius: f64) -> Vec<Vec<[f64; 3]>> {
    let mut cells = vec![vec![[0.0, 0.0, 0.5]]];
    let mut rho = radius;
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
    let reps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let cells = ring_colony(40.0);
    let shapes: Vec<CellShape> = cells
        .iter()
        .map(|c| CellShape {
            centres: c,
            radius: 0.5,
        })
        .collect();
    let dir = tempfile::tempdir().expect("temp dir");
    let t = Instant::now();
    let mut files = Vec::new();
    for depth in [8u8, 16] {
        let opts = RenderOptions {
            pixel_size_um: 0.1,
            size: ImageSize::Fixed {
                width: 1024,
                height: 1024,
            },
            centre_um: Some([0.0, 0.0]),
            bit_depth: depth,
            noise_sigma: 0.02,
            ..Default::default()
        };
        let frame = render_colony(&shapes, &opts).frame;
        let png = dir.path().join(format!("f{depth}.png"));
        frame.save_png(&png).expect("png");
        files.push((format!("{depth}-bit PNG"), png));
        if depth == 16 {
            let tif = dir.path().join("f16.tif");
            frame.to_gray16().save(&tif).expect("tiff");
            files.push(("16-bit TIFF".to_string(), tif));
        }
    }
    println!(
        "rendered 2 frames of 1024x1024 ({} spheres) in {:.0} ms",
        shapes.iter().map(|s| s.centres.len()).sum::<usize>(),
        t.elapsed().as_secs_f64() * 500.0
    );
    println!("| input | decode | Otsu | segment+measure | overlay | total (no overlay) |");
    println!("|---|---|---|---|---|---|");
    for (label, path) in &files {
        let (mut dec, mut thr, mut seg, mut ovl) = (0.0, 0.0, 0.0, 0.0);
        let mut area = 0.0;
        for _ in 0..reps {
            let t0 = Instant::now();
            let frame = read_frame(path).expect("decode");
            let t1 = Instant::now();
            let level = otsu_level(&frame.data);
            let pol = resolve_polarity(&frame, level, Polarity::Auto);
            let t2 = Instant::now();
            let (region, nums) = measure_frame(&frame, level, pol, 0.1).expect("colony");
            let t3 = Instant::now();
            let img = overlay(&frame, &region);
            let t4 = Instant::now();
            std::hint::black_box(img);
            area = nums[0];
            dec += (t1 - t0).as_secs_f64();
            thr += (t2 - t1).as_secs_f64();
            seg += (t3 - t2).as_secs_f64();
            ovl += (t4 - t3).as_secs_f64();
        }
        let ms = |s: f64| s * 1000.0 / reps as f64;
        println!(
            "| {label} | {:.1} ms | {:.1} ms | {:.1} ms | {:.1} ms | {:.1} ms |",
            ms(dec),
            ms(thr),
            ms(seg),
            ms(ovl),
            ms(dec + thr + seg)
        );
        println!(
            "  (area {area:.0} µm², expected about {:.0})",
            std::f64::consts::PI * 40.5 * 40.5
        );
    }
    // The fit of a long experiment: 600 frames, 200 bootstrap resamples.
    let times: Vec<f64> = (0..600).map(f64::from).collect();
    let areas: Vec<f64> = times
        .iter()
        .map(|&t| {
            100.0
                * (if t < 250.0 {
                    0.03 * t
                } else {
                    7.5 + 0.01 * (t - 250.0)
                })
                .exp()
        })
        .collect();
    let t = Instant::now();
    let fit = microcolony_analysis::fit_series(&times, &areas, 200, 1).expect("fit");
    println!(
        "fit of 600 points with 200 bootstrap resamples: {:.0} ms (t_c {:.2})",
        t.elapsed().as_secs_f64() * 1000.0,
        fit.invasion_time
    );
}
