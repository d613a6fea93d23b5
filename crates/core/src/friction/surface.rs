//! The surface (agarose and glass) friction of one sphere and its drift: the last part of the
//! step, after the cell–cell friction. [`drift_one`] is the law as the step applies it; for the
//! default law (regularized, against the horizontal velocity) [`drift_block`] does the same
//! four spheres per AVX2 instruction (decision 0010), with both of the law's branches
//! computed and one selected: the same operations in the same order, so the same bits (the
//! tests compare them).

use super::Prepared;
use crate::config::FrictionScheme;
use glam::DVec3;

/// The constants of the drift.
#[derive(Clone, Copy, Debug)]
pub struct Drift {
    /// The surface friction law, its mass the sphere's.
    pub law: Prepared,
    /// Friction against the full velocity (true) or its horizontal part.
    pub full: bool,
    /// dt/m and dt.
    pub dtm: f64,
    pub dt: f64,
    /// The implicit vertical drag's factor 1/(1 + dt·γ_n/m).
    pub normal_damp: f64,
}

/// One sphere: from the velocity w (kicked, with the cell–cell friction), the start-of-step
/// velocity `v_old` and the Coulomb force `cap`, the new velocity and position.
#[inline(always)]
pub fn drift_one(d: &Drift, cap: f64, w: DVec3, v_old: DVec3, x: DVec3) -> [DVec3; 2] {
    let (wf, vf) = if d.full {
        (w, v_old)
    } else {
        (DVec3::new(w.x, w.y, 0.0), DVec3::new(v_old.x, v_old.y, 0.0))
    };
    let f = d.law.force(cap, wf, || vf);
    let mut vn = w + d.dtm * f;
    vn.z *= d.normal_damp;
    let xn = crate::integrator::drift(x, vn, d.dt);
    [vn, xn]
}

/// |a − b|² summed x, y, z, as `NeighbourList::displacement2`.
#[inline(always)]
pub fn displacement2(a: DVec3, b: DVec3) -> f64 {
    (a.x - b.x).powi(2) + (a.y - b.y).powi(2) + (a.z - b.z).powi(2)
}

/// Whether [`drift_block`] takes the vector path for these constants.
pub fn vectorised(d: &Drift) -> bool {
    d.law.scheme() == FrictionScheme::Regularized && !d.full && crate::simd::avx2()
}

/// A block of consecutive spheres as the drift sees them, one entry per sphere in every slice:
/// the velocities w (kicked, with the cell–cell friction), the Coulomb forces, the positions
/// and velocities (updated in place) and the positions at the last neighbour build.
pub struct Block<'a> {
    pub w: [&'a [f64]; 3],
    pub caps: &'a [f64],
    pub pos: [&'a mut [f64]; 3],
    pub vel: [&'a mut [f64]; 3],
    pub x_ref: [&'a [f64]; 3],
}

/// [`drift_one`] for every sphere of a block. Returns the largest |v_new|² and the largest
/// displacement² since the last build (NaN ignored, as `f64::max` does). Four spheres per
/// instruction where [`vectorised`] is true.
///
/// # Panics
/// If the slices differ in length.
pub fn drift_block(d: &Drift, b: Block) -> (f64, f64) {
    let n = b.caps.len();
    assert!(
        b.w.iter().chain(b.x_ref.iter()).all(|a| a.len() == n)
            && b.pos.iter().chain(b.vel.iter()).all(|a| a.len() == n),
        "one entry per sphere"
    );
    #[cfg(target_arch = "x86_64")]
    {
        if vectorised(d) {
            // SAFETY: the CPU has AVX2 (`vectorised` checked it); the lengths agree.
            return unsafe { drift_block_avx2(d, b) };
        }
    }
    drift_block_scalar(d, b, 0)
}

/// [`drift_block`] sphere by sphere, from sphere `from` of the block on.
fn drift_block_scalar(d: &Drift, b: Block, from: usize) -> (f64, f64) {
    let Block {
        w,
        caps,
        pos: [x, y, z],
        vel: [vx, vy, vz],
        x_ref,
    } = b;
    let mut most = (0.0f64, 0.0f64);
    for k in from..caps.len() {
        let wk = DVec3::new(w[0][k], w[1][k], w[2][k]);
        let vo = DVec3::new(vx[k], vy[k], vz[k]);
        let xk = DVec3::new(x[k], y[k], z[k]);
        let rk = DVec3::new(x_ref[0][k], x_ref[1][k], x_ref[2][k]);
        let [vn, xn] = drift_one(d, caps[k], wk, vo, xk);
        (vx[k], vy[k], vz[k]) = (vn.x, vn.y, vn.z);
        (x[k], y[k], z[k]) = (xn.x, xn.y, xn.z);
        most.0 = most.0.max(vn.length_squared());
        most.1 = most.1.max(displacement2(xn, rk));
    }
    most
}

/// [`drift_block_scalar`] for the regularized law against the horizontal velocity, four
/// spheres per instruction; the last `len % 4` through the scalar code.
///
/// # Safety
/// The CPU must have AVX2, and all slices must have the length of `caps`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn drift_block_avx2(d: &Drift, b: Block) -> (f64, f64) {
    use std::arch::x86_64::*;
    let Block {
        w,
        caps,
        pos: [x, y, z],
        vel: [vx, vy, vz],
        x_ref,
    } = b;
    let n = caps.len();
    let set = _mm256_set1_pd;
    let m_dt = d.law.m_dt();
    let (visc_share, visc_drag) = d.law.visc();
    // The law's constants as the scalar law forms them.
    let viscous = set(m_dt * visc_share);
    let m_dt2 = set(m_dt * m_dt);
    let drag2 = set(visc_drag * visc_drag);
    let m_dt_v = set(m_dt);
    let (dtm, dt, damp) = (set(d.dtm), set(d.dt), set(d.normal_damp));
    let zero = _mm256_setzero_pd();
    let sign = set(-0.0);
    let (mut most_v, mut most_d) = (zero, zero);
    let mut k = 0;
    while k + 4 <= n {
        // SAFETY: k + 4 ≤ n, the length of every slice.
        unsafe {
            let ld = |a: &[f64]| _mm256_loadu_pd(a.as_ptr().add(k));
            let (wx, wy, wz) = (ld(w[0]), ld(w[1]), ld(w[2]));
            let cap = ld(caps);
            // s² = |w_h|², with the zero z component added as the scalar law adds it.
            let s2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(wx, wx), _mm256_mul_pd(wy, wy)),
                _mm256_mul_pd(zero, zero),
            );
            let cap2 = _mm256_mul_pd(cap, cap);
            // Coulomb: stick (m/dt) when (m/dt)²·s² ≤ cap², else cap/|w_h|.
            let stick = _mm256_cmp_pd::<_CMP_LE_OQ>(_mm256_mul_pd(m_dt2, s2), cap2);
            let coulomb = _mm256_blendv_pd(_mm256_div_pd(cap, _mm256_sqrt_pd(s2)), m_dt_v, stick);
            // Viscous while γ'²·s² ≤ cap².
            let visc = _mm256_cmp_pd::<_CMP_LE_OQ>(_mm256_mul_pd(drag2, s2), cap2);
            let neg = _mm256_xor_pd(_mm256_blendv_pd(coulomb, viscous, visc), sign);
            let (fx, fy, fz) = (
                _mm256_mul_pd(neg, wx),
                _mm256_mul_pd(neg, wy),
                _mm256_mul_pd(neg, zero),
            );
            let nvx = _mm256_add_pd(wx, _mm256_mul_pd(dtm, fx));
            let nvy = _mm256_add_pd(wy, _mm256_mul_pd(dtm, fy));
            let nvz = _mm256_mul_pd(_mm256_add_pd(wz, _mm256_mul_pd(dtm, fz)), damp);
            let st = |a: &mut [f64], v| _mm256_storeu_pd(a.as_mut_ptr().add(k), v);
            st(vx, nvx);
            st(vy, nvy);
            st(vz, nvz);
            let nx = _mm256_add_pd(ld(x), _mm256_mul_pd(dt, nvx));
            let ny = _mm256_add_pd(ld(y), _mm256_mul_pd(dt, nvy));
            let nz = _mm256_add_pd(ld(z), _mm256_mul_pd(dt, nvz));
            st(x, nx);
            st(y, ny);
            st(z, nz);
            let v2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(nvx, nvx), _mm256_mul_pd(nvy, nvy)),
                _mm256_mul_pd(nvz, nvz),
            );
            let (ex, ey, ez) = (
                _mm256_sub_pd(nx, ld(x_ref[0])),
                _mm256_sub_pd(ny, ld(x_ref[1])),
                _mm256_sub_pd(nz, ld(x_ref[2])),
            );
            let d2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(ex, ex), _mm256_mul_pd(ey, ey)),
                _mm256_mul_pd(ez, ez),
            );
            // maxpd returns its second operand when either is NaN: a NaN value is ignored.
            most_v = _mm256_max_pd(v2, most_v);
            most_d = _mm256_max_pd(d2, most_d);
        }
        k += 4;
    }
    let lanes = |v: __m256d| {
        let mut a = [0.0f64; 4];
        // SAFETY: a holds four f64.
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
        a.into_iter().fold(0.0f64, f64::max)
    };
    let rest = Block {
        w,
        caps,
        pos: [x, y, z],
        vel: [vx, vy, vz],
        x_ref,
    };
    let tail = drift_block_scalar(d, rest, k);
    (lanes(most_v).max(tail.0), lanes(most_d).max(tail.1))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The block kernel gives the scalar law's bits for every sphere, viscous and sliding, at
    /// rest, for any block length, and the same largest speed and displacement.
    #[test]
    fn block_gives_the_scalar_bits() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (m, dt) = (3e-4, 7.6e-6);
        let d = Drift {
            // γ near m/dt, so that a sliding sphere loses a good part of its speed in a step
            // and a wrong last bit of the law shows in the result.
            law: Prepared::new(FrictionScheme::Regularized, 30.0, 10.0, m, dt),
            full: false,
            dtm: dt / m,
            dt,
            normal_damp: 1.0 / (1.0 + dt * 0.1 / m),
        };
        let mut kinds = [0usize; 2];
        for round in 0..40 {
            let n = [0, 1, 3, 4, 5, 17, 64][round % 7];
            let scale = 10f64.powf(rng.gen_range(-3.0..1.0));
            let caps: Vec<f64> = (0..n)
                .map(|k| {
                    if k % 5 == 2 {
                        0.0
                    } else {
                        rng.gen_range(0.1..1.0)
                    }
                })
                .collect();
            let mut r =
                |a: f64| -> Vec<f64> { (0..n).map(|_| a * rng.gen_range(-1.0..1.0)).collect() };
            let mut w = [r(scale), r(scale), r(scale)];
            if n > 1 {
                (w[0][1], w[1][1]) = (0.0, 0.0);
            }
            let pos0 = [r(10.0), r(10.0), r(1.0)];
            let vel0 = [r(scale), r(scale), r(scale)];
            let x_ref = [r(10.0), r(10.0), r(1.0)];
            let wr = [&w[0][..], &w[1][..], &w[2][..]];
            let xr = [&x_ref[0][..], &x_ref[1][..], &x_ref[2][..]];
            let (mut p1, mut v1) = (pos0.clone(), vel0.clone());
            let (mut p2, mut v2) = (pos0.clone(), vel0.clone());
            let [a, b, c] = &mut p1;
            let [e, f, g] = &mut v1;
            let block = |pos, vel| Block {
                w: wr,
                caps: &caps,
                pos,
                vel,
                x_ref: xr,
            };
            let fast = drift_block(&d, block([a, b, c], [e, f, g]));
            let [a, b, c] = &mut p2;
            let [e, f, g] = &mut v2;
            let slow = drift_block_scalar(&d, block([a, b, c], [e, f, g]), 0);
            assert_eq!(fast.0.to_bits(), slow.0.to_bits(), "round {round}");
            assert_eq!(fast.1.to_bits(), slow.1.to_bits(), "round {round}");
            for q in 0..3 {
                for k in 0..n {
                    assert_eq!(p1[q][k].to_bits(), p2[q][k].to_bits(), "round {round}");
                    assert_eq!(v1[q][k].to_bits(), v2[q][k].to_bits(), "round {round}");
                }
            }
            // Which branch of the law each sphere took (the stick of its Coulomb branch
            // cannot occur: γ/(1 + dt·γ/m) < m/dt).
            let (_, drag) = d.law.visc();
            for k in 0..n {
                let s2 = w[0][k].powi(2) + w[1][k].powi(2);
                kinds[(drag * drag * s2 <= caps[k] * caps[k]) as usize] += 1;
            }
        }
        assert!(kinds.iter().all(|&k| k > 20), "sliding, viscous: {kinds:?}");
    }
}
