//! Sizes and drawing times of one frame of a stored run, rebuilt from its `cells.csv` and
//! `summary.json` (positions, heights, periphery, the invader; velocities, forces and loads are
//! not in cells.csv and are written as 0, ages as 0, lengths from the sphere chain):
//!
//!     cargo run --release -p microcolony-viz --example cells_csv_frame -- RUN_DIR OUT_DIR
//!
//! A benchmark of the writers and the renderer on a colony of real geometry, not a result.

use microcolony_viz::frame::{CellRecord, Frame, NO_PARENT};
use microcolony_viz::render::{self, Field, Style};
use microcolony_viz::vtk::{self, Encoding};
use std::path::PathBuf;
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (run, out) = (PathBuf::from(&args[1]), PathBuf::from(&args[2]));
    std::fs::create_dir_all(&out)?;
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json"))?)?;
    let a = summary["config"]["cell"]["diameter"].as_f64().unwrap() / 2.0;
    let mut f = Frame {
        time_min: summary["final_time_min"].as_f64().unwrap(),
        sphere_radius: a,
        invader: summary["invasion"]["invader"]["cell_id"]
            .as_u64()
            .map(|id| {
                let k = summary["invasion"]["invader"]["sphere_index"]
                    .as_u64()
                    .unwrap();
                (id, k as u32)
            }),
        cells: vec![],
        x: vec![],
        y: vec![],
        z: vec![],
        gap: vec![],
        vx: vec![],
        vy: vec![],
        vz: vec![],
        fx: vec![],
        fy: vec![],
        fz: vec![],
        load: vec![],
    };
    let mut r = csv::Reader::from_path(run.join("cells.csv"))?;
    for rec in r.records() {
        let rec = rec?;
        let id: u64 = rec[0].parse()?;
        let p = |k: usize| rec[k].parse::<f32>().unwrap();
        let n = f.x.len() as u32;
        if f.cells.last().map(|c| c.id) != Some(id) {
            f.cells.push(CellRecord {
                id,
                parent: NO_PARENT,
                founder: 0,
                generation: -1,
                clone: NO_PARENT,
                birth_min: f.time_min,
                length_um: 2.0 * a as f32,
                peripheral: &rec[6] == "true",
                first: n,
                count: 0,
            });
        } else {
            let i = f.x.len() - 1;
            let c = f.cells.last_mut().unwrap();
            c.length_um += ((p(2) - f.x[i]).powi(2) + (p(3) - f.y[i]).powi(2)).sqrt();
        }
        f.cells.last_mut().unwrap().count += 1;
        f.x.push(p(2));
        f.y.push(p(3));
        f.z.push(p(4));
        f.gap.push(p(5));
        for v in [
            &mut f.vx,
            &mut f.vy,
            &mut f.vz,
            &mut f.fx,
            &mut f.fy,
            &mut f.fz,
            &mut f.load,
        ] {
            v.push(0.0);
        }
    }
    let t = Instant::now();
    let mut vtp = Vec::new();
    vtk::write_vtp(&f, &mut vtp, Encoding::Appended)?;
    let vtk_s = t.elapsed().as_secs_f64();
    let mut b64 = Vec::new();
    vtk::write_vtp(&f, &mut b64, Encoding::Base64)?;
    let mut mcf = Vec::new();
    f.write(&mut mcf)?;
    std::fs::write(out.join("frame.vtp"), &vtp)?;
    println!(
        "{} cells, {} spheres: .vtp {} bytes raw ({:.1} ms to encode), {} bytes base64; frame file {} bytes",
        f.cells.len(),
        f.spheres(),
        vtp.len(),
        1e3 * vtk_s,
        b64.len(),
        mcf.len()
    );
    let style = Style::default();
    let field = Field::of(std::slice::from_ref(&f), &style);
    let reps = 5;
    let t = Instant::now();
    for _ in 0..reps {
        render::top_view(&f, &field, &style)?;
    }
    let top_s = t.elapsed().as_secs_f64() / reps as f64;
    let t = Instant::now();
    for _ in 0..reps {
        render::side_view(&f, &field, &style)?;
    }
    let side_s = t.elapsed().as_secs_f64() / reps as f64;
    let top = render::top_view(&f, &field, &style)?;
    let t = Instant::now();
    top.save(out.join("top.png"))?;
    let png_s = t.elapsed().as_secs_f64();
    render::side_view(&f, &field, &style)?.save(out.join("side.png"))?;
    println!(
        "render at {} px: top {:.1} ms, side {:.1} ms, PNG encode {:.1} ms (mean of {reps})",
        style.field_px,
        1e3 * top_s,
        1e3 * side_s,
        1e3 * png_s
    );
    Ok(())
}
