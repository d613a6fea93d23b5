//! Rendered views of colonies of known geometry.

use microcolony_viz::frame::{CellRecord, Frame, NO_PARENT};
use microcolony_viz::render::{self, Colour, Field, Style, MARGIN_LEFT, MARGIN_TOP};

const A: f64 = 0.7;

/// `n` straight cells of `k` spheres, spacing `s`, along x, rows 3 µm apart, flat on the glass;
/// the last sphere of the last cell `lift` µm above it.
fn rods(n: usize, k: usize, s: f64, lift: f32) -> Frame {
    let mut f = Frame {
        time_min: 42.0,
        sphere_radius: A,
        invader: None,
        cells: Vec::new(),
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
    for c in 0..n {
        let (col, row) = ((c % 4) as f64, (c / 4) as f64);
        f.cells.push(CellRecord {
            id: c as u64 + 1,
            parent: NO_PARENT,
            founder: 0,
            generation: 0,
            clone: c as u64 + 1,
            birth_min: 0.0,
            length_um: ((k - 1) as f64 * s + 2.0 * A) as f32,
            peripheral: false,
            first: (c * k) as u32,
            count: k as u32,
        });
        for j in 0..k {
            let last = c == n - 1 && j == k - 1;
            let gap = if last { lift } else { 0.0 };
            f.x.push((col * ((k - 1) as f64 * s + 4.0) + j as f64 * s) as f32);
            f.y.push((row * 3.0) as f32);
            f.z.push(A as f32 + gap);
            f.gap.push(gap);
            for v in [
                &mut f.vx, &mut f.vy, &mut f.vz, &mut f.fx, &mut f.fy, &mut f.fz,
            ] {
                v.push(0.0);
            }
            f.load.push(1.0);
        }
    }
    f
}

fn is_red(p: &image::Rgb<u8>) -> bool {
    p.0 == [220, 20, 30]
}

#[test]
fn a_colony_of_known_geometry_covers_its_capsules_area() {
    // 12 rods of 5 spheres 0.6 µm apart: capsules of straight length 2.4 µm and radius a.
    let (n, k, s) = (12, 5, 0.6);
    let f = rods(n, k, s, 0.0);
    let style = Style {
        field_px: 600,
        ..Style::default()
    };
    let field = Field::of(std::slice::from_ref(&f), &style);
    let img = render::top_view(&f, &field, &style).unwrap();
    assert_eq!(img.dimensions(), render::top_size(&style));
    let (x0, y0, x1, y1) = render::top_field_rect(&style);
    let covered = (y0..y1)
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .filter(|&(x, y)| img.get_pixel(x, y).0 != [255, 255, 255])
        .count() as f64;
    let capsule = (k - 1) as f64 * s * 2.0 * A + std::f64::consts::PI * A * A;
    let expected = n as f64 * capsule / (field.pixel * field.pixel);
    // Pixel-centre sampling of a boundary of ~60 px perimeter per capsule: well under 1 %.
    let err = (covered - expected).abs() / expected;
    assert!(
        err < 0.01,
        "covered {covered} px, expected {expected:.0} px ({err:.4})"
    );
}

#[test]
fn the_invader_is_ringed_in_both_views_and_only_when_there_is_one() {
    let mut f = rods(8, 4, 0.6, 0.9);
    let style = Style {
        field_px: 400,
        exaggeration: 4.0,
        colour: Colour::Height,
    };
    let field = Field::of(std::slice::from_ref(&f), &style);
    let (i, x, y) = (f.spheres() - 1, *f.x.last().unwrap(), *f.y.last().unwrap());
    let half = 0.5 * style.field_px as f64;
    let u = MARGIN_LEFT as f64 + half + (x as f64 - field.cx) / field.pixel;
    let v_top = MARGIN_TOP as f64 + half - (y as f64 - field.cy) / field.pixel;
    let r = A / field.pixel;
    let red_near = |img: &image::RgbImage, u: f64, v: f64| {
        img.enumerate_pixels()
            .filter(|(px, py, p)| {
                let d = ((*px as f64 + 0.5 - u).powi(2) + (*py as f64 + 0.5 - v).powi(2)).sqrt();
                is_red(p) && d <= r + 6.0
            })
            .count()
    };
    let plain = render::top_view(&f, &field, &style).unwrap();
    assert_eq!(plain.pixels().filter(|p| is_red(p)).count(), 0);
    f.invader = Some((f.cells.last().unwrap().id, 3));
    assert_eq!(f.invader_sphere(), Some(i));
    let top = render::top_view(&f, &field, &style).unwrap();
    // A ring of width 3 px at radius r + 2 around the invading sphere.
    let ring = std::f64::consts::PI * ((r + 5.0).powi(2) - (r + 2.0).powi(2));
    assert!(red_near(&top, u, v_top) as f64 > 0.8 * ring, "top view");
    // Side view: the sphere's centre at a + 4 × 0.9 µm above the glass line.
    let side = render::side_view(&f, &field, &style).unwrap();
    assert_eq!(side.width(), top.width());
    let glass = (0..side.height())
        .find(|&py| side.get_pixel(MARGIN_LEFT + 1, py).0 == [200, 210, 220])
        .unwrap() as f64;
    let v_side = glass - (0.9 * 4.0 + A) / field.pixel;
    assert!(red_near(&side, u, v_side) as f64 > 0.8 * ring, "side view");
}

#[test]
fn every_colouring_draws_every_cell() {
    let f = rods(8, 4, 0.6, 0.5);
    for colour in Colour::ALL {
        let style = Style {
            colour,
            field_px: 300,
            ..Style::default()
        };
        let field = Field::of(std::slice::from_ref(&f), &style);
        let img = render::top_view(&f, &field, &style).unwrap();
        let half = 0.5 * style.field_px as f64;
        // The centre of each cell's middle sphere is drawn (not background).
        for c in &f.cells {
            let i = (c.first + 1) as usize;
            let u = MARGIN_LEFT as f64 + half + (f.x[i] as f64 - field.cx) / field.pixel;
            let v = MARGIN_TOP as f64 + half - (f.y[i] as f64 - field.cy) / field.pixel;
            let p = img.get_pixel(u as u32, v as u32).0;
            assert_ne!(p, [255, 255, 255], "{colour:?}, cell {}", c.id);
        }
    }
}
