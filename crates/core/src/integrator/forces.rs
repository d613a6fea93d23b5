//! The force evaluation both schemes share: the Hertz pair pass over the half list, then the
//! per-cell force pass (bonds, bending, glass, agarose loads, surface-friction caps and, for
//! the inertial scheme, the kick u = v + (dt/m)·F taken while F is at hand).

use super::{Colony, Model};
use crate::laws::cell::{CellLoad, CellLoadParams};
use crate::laws::{hertz, ForceContext};
use crate::passes::{self, cells};
use crate::profile::Clock;
use crate::state::State;

/// The buffers the evaluation fills: per pair, per cell and per sphere.
#[derive(Clone, Debug, Default)]
pub struct ForceBuffers {
    /// Per cell: the loads of the last force pass.
    pub cell_loads: Vec<CellLoad>,
    /// Per sphere: the surface-friction cap.
    pub friction_cap: Vec<f64>,
    /// Per pair of the half list: [unit normal from j to i, Hertz force] (force 0: no contact).
    pub pair_nf: Vec<[f64; 4]>,
    /// Kicked velocities u = v + dtm·F (unused, and left as v, when dtm = 0).
    pub ux: Vec<f64>,
    pub uy: Vec<f64>,
    pub uz: Vec<f64>,
}

impl ForceBuffers {
    /// Sized for `spheres` spheres and `cells` cells (the pair buffer follows the list).
    pub fn resize(&mut self, spheres: usize, cells: usize) {
        for v in [
            &mut self.friction_cap,
            &mut self.ux,
            &mut self.uy,
            &mut self.uz,
        ] {
            v.resize(spheres, 0.0);
        }
        self.cell_loads.resize(cells, CellLoad::default());
    }

    /// The forces of the state into `s.fx/fy/fz` and these buffers; `dtm` = dt/m of the kick
    /// (0: none). Returns the largest gap of a sphere to the glass.
    pub fn evaluate(
        &mut self,
        m: &Model,
        c: &Colony,
        s: &mut State,
        clock: &mut Clock,
        dtm: f64,
    ) -> f64 {
        let ex = m.execution;
        let a = m.config.sphere_radius();
        let pre = hertz::prefactor(m.cell_e_star, a);
        passes::pairs::hertz(
            ex,
            &mut self.pair_nf,
            c.neighbours,
            [&s.x, &s.y, &s.z],
            2.0 * a,
            pre,
        );
        clock.lap(1);
        let mut fx = std::mem::take(&mut s.fx);
        let mut fy = std::mem::take(&mut s.fy);
        let mut fz = std::mem::take(&mut s.fz);
        let summary = {
            let kernel = cells::ForceKernel {
                // The kernel computes each cell's loads and writes them to `cell_loads`; the
                // context's `cells` is not read.
                ctx: ForceContext {
                    state: s,
                    neighbours: c.neighbours,
                    geometry: c.geometry,
                    cells: &[],
                    radius: a,
                    depth: m.config.cell.diameter,
                    agarose_modulus: m.loading_modulus,
                    cell_e_star: m.cell_e_star,
                },
                load_params: CellLoadParams::new(m.config, m.loading_modulus),
                glass: *m.glass,
                ext: m.external,
                pair_nf: &self.pair_nf,
                alpha: m.config.surface_friction.alpha,
                k: m.friction_coefficient,
                dtm,
                avx2: ex.avx2(),
            };
            let out = cells::SphereOut {
                fx: &mut fx,
                fy: &mut fy,
                fz: &mut fz,
                caps: &mut self.friction_cap,
                ux: &mut self.ux,
                uy: &mut self.uy,
                uz: &mut self.uz,
            };
            cells::force_pass(ex, &kernel, &mut self.cell_loads, out)
        };
        (s.fx, s.fy, s.fz) = (fx, fy, fz);
        summary.gap
    }
}
