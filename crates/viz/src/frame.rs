//! The colony at one instant as the viewers need it, captured from a `&Simulation` (reading
//! only: output is observation), and its compact file.
//!
//! What the state holds is written as it is; what it does not hold is derived and says so:
//! a cell's **generation** and **clone** come from the births a [`Lineage`] has seen (the
//! state keeps only each cell's mother id), and are −1 / unknown for a cell whose mother was
//! never observed. The vertical agarose load is the load of the last force evaluation; the
//! periphery flag is measured on a fresh raster, as in `cells.csv`.
//!
//! File (`frame_NNNNN.mcf`, little-endian): the 8 bytes `MCFRAME1`, a u32 length and a JSON
//! header ([`Header`]), then the cell columns and the sphere columns in the order of
//! [`Frame::write`]. f32 for the sphere columns (enough to look at: 10⁻⁵ µm at 100 µm).

use anyhow::{bail, Context, Result};
use microcolony::geometry::Geometry;
use microcolony::laws::agarose;
use microcolony::state::State;
use microcolony::Simulation;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::Path;

const MAGIC: &[u8; 8] = b"MCFRAME1";

/// The generation whose cells name the clones that [`Lineage`] colours (2³ = 8 per founder).
pub const CLONE_GENERATION: i32 = 3;

/// The mother id of a founder (as in the state).
pub const NO_PARENT: u64 = u64::MAX;

/// One cell of a frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellRecord {
    pub id: u64,
    /// Mother's id ([`NO_PARENT`] for a founder).
    pub parent: u64,
    /// Which founder (0 or 1) the cell descends from.
    pub founder: u8,
    /// Divisions since the founder (0), or −1 when not known (derived, see [`Lineage`]).
    pub generation: i32,
    /// Id of its ancestor of generation [`CLONE_GENERATION`] (its own id if younger), or
    /// [`NO_PARENT`] when not known.
    pub clone: u64,
    /// Simulated time of birth (min).
    pub birth_min: f64,
    /// Rest length ℓ, tip to tip (µm).
    pub length_um: f32,
    /// Peripheral (under the agarose edge), on a fresh raster as in cells.csv.
    pub peripheral: bool,
    /// Its spheres: `first..first + count` of the frame's sphere columns.
    pub first: u32,
    pub count: u32,
}

/// The frame's header (JSON in the file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub time_min: f64,
    /// Sphere radius a (µm).
    pub sphere_radius: f64,
    pub cells: usize,
    pub spheres: usize,
    /// The first invasion so far: the invading cell's id and its sphere (index within the cell).
    pub invader: Option<(u64, u32)>,
}

/// The colony at one instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    pub time_min: f64,
    pub sphere_radius: f64,
    pub invader: Option<(u64, u32)>,
    pub cells: Vec<CellRecord>,
    /// Sphere centres (µm).
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub z: Vec<f32>,
    /// Height of the sphere's bottom above the glass (µm; negative when indenting it).
    pub gap: Vec<f32>,
    /// Velocity (µm/h).
    pub vx: Vec<f32>,
    pub vy: Vec<f32>,
    pub vz: Vec<f32>,
    /// Sum of the conservative forces of the last evaluation (contacts, bonds, bending, glass,
    /// agarose; nN). The friction is not in it: it is solved into the velocities.
    pub fx: Vec<f32>,
    pub fy: Vec<f32>,
    pub fz: Vec<f32>,
    /// Vertical agarose load N pressing the sphere onto the glass (nN).
    pub load: Vec<f32>,
}

/// Generations and clones of the cells, derived from the births seen: the state keeps only each
/// cell's mother, so a cell's generation is known when its mother was observed before it
/// divided. Observing at every sample (1 simulated minute by default, far below a cell's
/// lifetime) sees every mother.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Lineage {
    /// Ordered, so that a checkpoint of it is the same bytes every time.
    known: BTreeMap<u64, (i32, u64)>,
}

impl Lineage {
    /// Records the cells of `s` not seen before.
    pub fn observe(&mut self, s: &State) {
        for c in 0..s.cells() {
            let id = s.id[c];
            if self.known.contains_key(&id) {
                continue;
            }
            let entry = if s.parent[c] == NO_PARENT {
                (0, id)
            } else if let Some(&(g, clone)) = self.known.get(&s.parent[c]) {
                if g < 0 {
                    (-1, NO_PARENT)
                } else if g < CLONE_GENERATION {
                    (g + 1, id)
                } else {
                    (g + 1, clone)
                }
            } else {
                (-1, NO_PARENT)
            };
            self.known.insert(id, entry);
        }
    }

    /// (generation, clone) of a cell id, or (−1, [`NO_PARENT`]) when not known.
    pub fn of(&self, id: u64) -> (i32, u64) {
        self.known.get(&id).copied().unwrap_or((-1, NO_PARENT))
    }
}

impl Frame {
    /// The colony now. Reads the simulation only.
    pub fn capture(sim: &Simulation, lineage: &Lineage) -> Frame {
        let s = &sim.state;
        let mut fresh = Geometry::default();
        fresh.refresh_with(s, sim.geometry_params(), sim.execution());
        // The loads of the last force evaluation, when it was made on this state.
        let ctx = sim.context();
        let loads_valid = ctx.cells.len() == s.cells()
            && sim.geometry.cell_disk.len() == s.cells()
            && !sim.geometry.disks.is_empty();
        let n = s.spheres();
        let f = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
        let cells = (0..s.cells())
            .map(|c| {
                let (generation, clone) = lineage.of(s.id[c]);
                CellRecord {
                    id: s.id[c],
                    parent: s.parent[c],
                    founder: s.founder[c],
                    generation,
                    clone,
                    birth_min: s.birth_time[c] * 60.0,
                    length_um: s.rest_length[c] as f32,
                    peripheral: fresh.peripheral[c],
                    first: s.first[c],
                    count: s.count[c],
                }
            })
            .collect();
        Frame {
            time_min: sim.minutes(),
            sphere_radius: sim.config.sphere_radius(),
            invader: sim
                .invasion
                .as_ref()
                .map(|i| (i.invader.cell_id, i.invader.sphere_index as u32)),
            cells,
            x: f(&s.x),
            y: f(&s.y),
            z: f(&s.z),
            gap: (0..n)
                .map(|i| sim.glass.gap(s.x[i], s.y[i], s.z[i]) as f32)
                .collect(),
            vx: f(&s.vx),
            vy: f(&s.vy),
            vz: f(&s.vz),
            fx: f(&s.fx),
            fy: f(&s.fy),
            fz: f(&s.fz),
            load: (0..n)
                .map(|i| {
                    if loads_valid {
                        agarose::sphere_load(i, &ctx) as f32
                    } else {
                        f32::NAN
                    }
                })
                .collect(),
        }
    }

    pub fn spheres(&self) -> usize {
        self.x.len()
    }

    /// The cell of each sphere.
    pub fn owner(&self) -> Vec<u32> {
        let mut o = vec![0; self.spheres()];
        for (c, cell) in self.cells.iter().enumerate() {
            for k in cell.first..cell.first + cell.count {
                o[k as usize] = c as u32;
            }
        }
        o
    }

    /// The invading sphere's index in the frame, when the invading cell is still in it.
    pub fn invader_sphere(&self) -> Option<usize> {
        let (id, k) = self.invader?;
        let c = self.cells.iter().find(|c| c.id == id)?;
        (k < c.count).then_some((c.first + k) as usize)
    }

    pub fn header(&self) -> Header {
        Header {
            time_min: self.time_min,
            sphere_radius: self.sphere_radius,
            cells: self.cells.len(),
            spheres: self.spheres(),
            invader: self.invader,
        }
    }

    /// The frame file: magic, header, then cell and sphere columns.
    pub fn write(&self, w: &mut impl Write) -> Result<()> {
        let header = serde_json::to_vec(&self.header())?;
        w.write_all(MAGIC)?;
        w.write_all(&(header.len() as u32).to_le_bytes())?;
        w.write_all(&header)?;
        let mut buf = Vec::with_capacity(self.cells.len() * 45 + self.spheres() * 44);
        for c in &self.cells {
            buf.extend(c.id.to_le_bytes());
            buf.extend(c.parent.to_le_bytes());
            buf.extend(c.clone.to_le_bytes());
            buf.extend(c.birth_min.to_le_bytes());
            buf.extend(c.generation.to_le_bytes());
            buf.extend(c.length_um.to_le_bytes());
            buf.extend(c.count.to_le_bytes());
            buf.push(c.founder);
            buf.push(c.peripheral as u8);
        }
        for col in self.columns() {
            for v in col {
                buf.extend(v.to_le_bytes());
            }
        }
        w.write_all(&buf)?;
        Ok(())
    }

    fn columns(&self) -> [&Vec<f32>; 11] {
        [
            &self.x, &self.y, &self.z, &self.gap, &self.vx, &self.vy, &self.vz, &self.fx, &self.fy,
            &self.fz, &self.load,
        ]
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        let mut f = std::io::BufWriter::new(
            std::fs::File::create(path)
                .with_context(|| format!("could not create {}", path.display()))?,
        );
        self.write(&mut f)?;
        f.flush()?;
        Ok(())
    }

    pub fn load(path: &Path) -> Result<Frame> {
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .with_context(|| format!("could not open the frame file {}", path.display()))?
            .read_to_end(&mut bytes)?;
        Self::read(&bytes).with_context(|| {
            format!(
                "{} is not a frame file of this version (write it again with `microcolony run --frames-every`)",
                path.display()
            )
        })
    }

    pub fn read(bytes: &[u8]) -> Result<Frame> {
        let mut r = Reader { bytes, at: 0 };
        if r.take(8)? != MAGIC {
            bail!("it does not start with MCFRAME1");
        }
        let len = u32::from_le_bytes(r.array()?) as usize;
        let h: Header = serde_json::from_slice(r.take(len)?)?;
        let mut cells = Vec::with_capacity(h.cells);
        let mut first = 0u32;
        for _ in 0..h.cells {
            let id = u64::from_le_bytes(r.array()?);
            let parent = u64::from_le_bytes(r.array()?);
            let clone = u64::from_le_bytes(r.array()?);
            let birth_min = f64::from_le_bytes(r.array()?);
            let generation = i32::from_le_bytes(r.array()?);
            let length_um = f32::from_le_bytes(r.array()?);
            let count = u32::from_le_bytes(r.array()?);
            let [founder, peripheral] = r.array()?;
            cells.push(CellRecord {
                id,
                parent,
                founder,
                generation,
                clone,
                birth_min,
                length_um,
                peripheral: peripheral != 0,
                first,
                count,
            });
            first += count;
        }
        if first as usize != h.spheres {
            bail!(
                "its cells hold {first} spheres, its header says {}",
                h.spheres
            );
        }
        let mut col = || -> Result<Vec<f32>> {
            (0..h.spheres)
                .map(|_| Ok(f32::from_le_bytes(r.array()?)))
                .collect()
        };
        let (x, y, z, gap) = (col()?, col()?, col()?, col()?);
        let (vx, vy, vz) = (col()?, col()?, col()?);
        let (fx, fy, fz, load) = (col()?, col()?, col()?, col()?);
        if r.at != bytes.len() {
            bail!(
                "{} bytes left over after the last column",
                bytes.len() - r.at
            );
        }
        Ok(Frame {
            time_min: h.time_min,
            sphere_radius: h.sphere_radius,
            invader: h.invader,
            cells,
            x,
            y,
            z,
            gap,
            vx,
            vy,
            vz,
            fx,
            fy,
            fz,
            load,
        })
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8]> {
        if self.at + n > self.bytes.len() {
            bail!("it ends early (at byte {})", self.bytes.len());
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N]> {
        Ok(self.take(N)?.try_into().expect("length N"))
    }
}

/// What a run records for the viewers: a frame every `vtk_every` and every `frames_every`
/// simulated minutes (at the first sample at or after each multiple), and always one at the
/// stop. Frames are kept in memory and written with the run's other files at the end.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Recorder {
    vtk_every: Option<f64>,
    frames_every: Option<f64>,
    next_vtk: f64,
    next_frames: f64,
    lineage: Lineage,
    /// Each frame, and whether it goes to the VTK series and to the frame files.
    pub frames: Vec<(Frame, bool, bool)>,
    /// Wall time spent observing (lineage and capture), s: what the outputs cost the run.
    pub observe_s: f64,
}

impl Recorder {
    /// Intervals in simulated minutes (None: that output is off).
    pub fn new(vtk_every: Option<f64>, frames_every: Option<f64>) -> Self {
        Self {
            vtk_every,
            frames_every,
            ..Default::default()
        }
    }

    pub fn active(&self) -> bool {
        self.vtk_every.is_some() || self.frames_every.is_some()
    }

    /// At every sample of the run.
    pub fn on_sample(&mut self, sim: &Simulation) {
        if !self.active() {
            return;
        }
        let started = std::time::Instant::now();
        self.lineage.observe(&sim.state);
        let t = sim.minutes();
        let due = |every: Option<f64>, next: &mut f64| match every {
            Some(e) if t + 1e-9 >= *next => {
                while *next <= t + 1e-9 {
                    *next += e;
                }
                true
            }
            _ => false,
        };
        let v = due(self.vtk_every, &mut self.next_vtk);
        let f = due(self.frames_every, &mut self.next_frames);
        if v || f {
            self.frames.push((Frame::capture(sim, &self.lineage), v, f));
        }
        self.observe_s += started.elapsed().as_secs_f64();
    }

    /// At the stop: the last frame is always recorded (into both series that are on).
    pub fn finish(&mut self, sim: &Simulation) {
        if !self.active() {
            return;
        }
        let started = std::time::Instant::now();
        self.lineage.observe(&sim.state);
        let (v, f) = (self.vtk_every.is_some(), self.frames_every.is_some());
        match self.frames.last_mut() {
            Some(last) if last.0.time_min == sim.minutes() => {
                last.1 |= v;
                last.2 |= f;
            }
            _ => self.frames.push((Frame::capture(sim, &self.lineage), v, f)),
        }
        self.observe_s += started.elapsed().as_secs_f64();
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    pub(crate) fn two_cells() -> Frame {
        Frame {
            time_min: 12.5,
            sphere_radius: 0.7,
            invader: Some((8, 1)),
            cells: vec![
                CellRecord {
                    id: 7,
                    parent: NO_PARENT,
                    founder: 0,
                    generation: 0,
                    clone: 7,
                    birth_min: 0.0,
                    length_um: 3.0,
                    peripheral: true,
                    first: 0,
                    count: 2,
                },
                CellRecord {
                    id: 8,
                    parent: 7,
                    founder: 1,
                    generation: -1,
                    clone: NO_PARENT,
                    birth_min: 3.25,
                    length_um: 3.5,
                    peripheral: false,
                    first: 2,
                    count: 3,
                },
            ],
            x: vec![0.0, 1.0, 2.0, 3.0, 4.0],
            y: vec![0.5; 5],
            z: vec![0.7, 0.7, 0.8, 0.9, 1.5],
            gap: vec![0.0, 0.0, 0.1, 0.2, 0.8],
            vx: vec![1.0; 5],
            vy: vec![-1.0; 5],
            vz: vec![0.25; 5],
            fx: vec![2.0; 5],
            fy: vec![3.0; 5],
            fz: vec![-4.0; 5],
            load: vec![0.5, 0.6, 0.7, 0.8, 0.9],
        }
    }

    #[test]
    fn a_frame_file_reads_back_to_the_same_frame() {
        let f = two_cells();
        let mut bytes = Vec::new();
        f.write(&mut bytes).unwrap();
        assert_eq!(Frame::read(&bytes).unwrap(), f);
        assert_eq!(f.invader_sphere(), Some(3));
        assert_eq!(f.owner(), vec![0, 0, 1, 1, 1]);
        // A cut file is refused, not misread.
        assert!(Frame::read(&bytes[..bytes.len() - 1]).is_err());
    }

    #[test]
    fn lineage_counts_generations_from_observed_mothers() {
        let mut s = State::default();
        let p = [glam_free(0.0)];
        s.push_cell(&p, &p, 2.0, 1.0, 1, NO_PARENT, 0, 0.0);
        let mut l = Lineage::default();
        l.observe(&s);
        let mut id = 1;
        for _ in 0..5 {
            let mother = id;
            id += 1;
            s.push_cell(&p, &p, 2.0, 1.0, id, mother, 0, 0.0);
            l.observe(&s);
        }
        assert_eq!(l.of(1), (0, 1));
        assert_eq!(l.of(4), (3, 4));
        assert_eq!(l.of(6), (5, 4), "the clone is the generation-3 ancestor");
        // A cell whose mother was never seen has no known generation.
        s.push_cell(&p, &p, 2.0, 1.0, 100, 99, 0, 0.0);
        l.observe(&s);
        assert_eq!(l.of(100), (-1, NO_PARENT));
    }

    fn glam_free(x: f64) -> glam::DVec3 {
        glam::DVec3::new(x, 0.0, 0.0)
    }
}
