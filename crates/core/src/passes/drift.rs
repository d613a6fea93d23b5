//! The drift pass: x ← x + dt·v for every sphere, in runs of consecutive spheres that run in
//! parallel, measuring on the way the largest speed and the largest displacement since the
//! neighbour list was built.

use crate::laws::motion;
use crate::parallel::Execution;
use crate::state::State;
use glam::DVec3;

/// x ← x + dt·v for every sphere of `s`. Returns (largest speed², largest displacement² from
/// `refs`, the positions at the last neighbour build; infinite for a sphere added since).
pub fn drift(ex: &Execution, s: &mut State, refs: [&[f64]; 3], dt: f64) -> (f64, f64) {
    drift_pass(
        ex,
        [&mut s.x, &mut s.y, &mut s.z],
        [&mut s.vx, &mut s.vy, &mut s.vz],
        |first, pos, vel| {
            let [x, y, z] = pos;
            let [vx, vy, vz] = vel;
            let mut most = (0.0f64, 0.0f64);
            for k in 0..x.len() {
                let v = DVec3::new(vx[k], vy[k], vz[k]);
                let xn = motion::drift(DVec3::new(x[k], y[k], z[k]), v, dt);
                (x[k], y[k], z[k]) = (xn.x, xn.y, xn.z);
                most.0 = most.0.max(v.length_squared());
                let i = first + k;
                let d2 = if i < refs[0].len() {
                    (xn.x - refs[0][i]).powi(2)
                        + (xn.y - refs[1][i]).powi(2)
                        + (xn.z - refs[2][i]).powi(2)
                } else {
                    f64::INFINITY
                };
                most.1 = most.1.max(d2);
            }
            most
        },
    )
}

/// The drift pass over runs of consecutive spheres: `f(first, [x, y, z], [vx, vy, vz])` updates
/// spheres `first..first + x.len()` (the slices hold exactly them) and returns two values whose
/// maxima over all spheres are returned. The kernel loops over its run itself, so nothing is
/// called per sphere.
fn drift_pass<F>(ex: &Execution, pos: [&mut [f64]; 3], vel: [&mut [f64]; 3], f: F) -> (f64, f64)
where
    F: Fn(usize, [&mut [f64]; 3], [&mut [f64]; 3]) -> (f64, f64) + Sync,
{
    fn rec<F>(
        first: usize,
        pos: [&mut [f64]; 3],
        vel: [&mut [f64]; 3],
        grain: usize,
        f: &F,
    ) -> (f64, f64)
    where
        F: Fn(usize, [&mut [f64]; 3], [&mut [f64]; 3]) -> (f64, f64) + Sync,
    {
        let n = pos[0].len();
        if n <= grain {
            return f(first, pos, vel);
        }
        let mid = n / 2;
        let [x, y, z] = pos;
        let [vx, vy, vz] = vel;
        let ((x, x2), (y, y2), (z, z2)) = (
            x.split_at_mut(mid),
            y.split_at_mut(mid),
            z.split_at_mut(mid),
        );
        let ((vx, vx2), (vy, vy2), (vz, vz2)) = (
            vx.split_at_mut(mid),
            vy.split_at_mut(mid),
            vz.split_at_mut(mid),
        );
        let (a, b) = rayon::join(
            || rec(first, [x, y, z], [vx, vy, vz], grain, f),
            || rec(first + mid, [x2, y2, z2], [vx2, vy2, vz2], grain, f),
        );
        (a.0.max(b.0), a.1.max(b.1))
    }
    let n = pos[0].len();
    assert!(
        pos.iter().chain(vel.iter()).all(|a| a.len() == n),
        "one position and one velocity per sphere"
    );
    let grain = if ex.serial(n) { n.max(1) } else { ex.chunk() };
    rec(0, pos, vel, grain, &f)
}
