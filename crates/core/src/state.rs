//! The colony's state as struct-of-arrays: spheres (positions, velocities, forces, owner) and
//! cells (sphere range, rest length, growth rate, identity). Spheres of one cell are contiguous,
//! in order along the cell's axis.

/// All dynamic state of a colony. Lengths µm, velocities µm/h, forces nN.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct State {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    pub vz: Vec<f64>,
    pub fx: Vec<f64>,
    pub fy: Vec<f64>,
    pub fz: Vec<f64>,
    /// Index of the cell each sphere belongs to.
    pub owner: Vec<u32>,

    /// Index of each cell's first sphere.
    pub first: Vec<u32>,
    /// Number of spheres of each cell.
    pub count: Vec<u32>,
    /// Rest length ℓ (tip to tip, µm).
    pub rest_length: Vec<f64>,
    /// dℓ/dt (µm/h).
    pub growth_rate: Vec<f64>,
    /// Unique id of each cell (never reused).
    pub id: Vec<u64>,
    /// Id of the mother (u64::MAX for a founder).
    pub parent: Vec<u64>,
    /// Which founder (0 or 1) the cell descends from.
    pub founder: Vec<u8>,
    /// Simulated time at which the cell was born (h).
    pub birth_time: Vec<f64>,

    /// Simulated time (h).
    pub time: f64,
    pub next_id: u64,
}

impl State {
    pub fn spheres(&self) -> usize {
        self.x.len()
    }

    pub fn cells(&self) -> usize {
        self.first.len()
    }

    pub fn position(&self, i: usize) -> glam::DVec3 {
        glam::DVec3::new(self.x[i], self.y[i], self.z[i])
    }

    pub fn velocity(&self, i: usize) -> glam::DVec3 {
        glam::DVec3::new(self.vx[i], self.vy[i], self.vz[i])
    }

    /// Sphere index range of cell `c`.
    pub fn range(&self, c: usize) -> std::ops::Range<usize> {
        let f = self.first[c] as usize;
        f..f + self.count[c] as usize
    }

    /// Appends one cell whose spheres are given (positions and velocities).
    #[allow(clippy::too_many_arguments)]
    pub fn push_cell(
        &mut self,
        positions: &[glam::DVec3],
        velocities: &[glam::DVec3],
        rest_length: f64,
        growth_rate: f64,
        id: u64,
        parent: u64,
        founder: u8,
        birth_time: f64,
    ) {
        let c = self.first.len() as u32;
        self.first.push(self.x.len() as u32);
        self.count.push(positions.len() as u32);
        self.rest_length.push(rest_length);
        self.growth_rate.push(growth_rate);
        self.id.push(id);
        self.parent.push(parent);
        self.founder.push(founder);
        self.birth_time.push(birth_time);
        for (p, v) in positions.iter().zip(velocities) {
            self.x.push(p.x);
            self.y.push(p.y);
            self.z.push(p.z);
            self.vx.push(v.x);
            self.vy.push(v.y);
            self.vz.push(v.z);
            self.fx.push(0.0);
            self.fy.push(0.0);
            self.fz.push(0.0);
            self.owner.push(c);
        }
    }

    /// Empties every array but keeps its capacity (so rebuilding does not allocate).
    pub fn clear(&mut self) {
        for v in [
            &mut self.x,
            &mut self.y,
            &mut self.z,
            &mut self.vx,
            &mut self.vy,
            &mut self.vz,
            &mut self.fx,
            &mut self.fy,
            &mut self.fz,
            &mut self.rest_length,
            &mut self.growth_rate,
            &mut self.birth_time,
        ] {
            v.clear();
        }
        self.owner.clear();
        self.first.clear();
        self.count.clear();
        self.id.clear();
        self.parent.clear();
        self.founder.clear();
    }

    /// Projected (x, y) length of cell `c`'s centre-line polyline (µm).
    pub fn projected_centreline(&self, c: usize) -> f64 {
        let r = self.range(c);
        (r.start..r.end - 1)
            .map(|i| {
                ((self.x[i + 1] - self.x[i]).powi(2) + (self.y[i + 1] - self.y[i]).powi(2)).sqrt()
            })
            .sum()
    }

    /// Centre of mass (x, y) of cell `c`.
    pub fn cell_centre(&self, c: usize) -> (f64, f64) {
        let r = self.range(c);
        let n = r.len() as f64;
        let (sx, sy) = r.fold((0.0, 0.0), |(sx, sy), i| (sx + self.x[i], sy + self.y[i]));
        (sx / n, sy / n)
    }
}
