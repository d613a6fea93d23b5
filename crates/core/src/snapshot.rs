//! A run's complete state as plain data ([`Simulation::snapshot`], [`Simulation::restore`]):
//! what a checkpoint holds, so that a restored run continues bit for bit as the original
//! would have. Everything a step reads from an earlier step is here: the configuration, the
//! state, the neighbour list and the positions it was built at, the geometry (refreshed only
//! every `colony.geometry_interval` steps), the random stream's position, the counters and
//! flags, the integrator's carried state ([`Carried`]) and the run loop's next sample time.
//! No I/O: the file format, its checksum and the atomic writes are the program's (the CLI).

use crate::config::Config;
use crate::geometry::Geometry;
use crate::integrator::Carried;
use crate::neighbour::NeighbourList;
use crate::record::Invasion;
#[cfg(test)]
use crate::simulation::Simulation;
use crate::state::State;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// The state of a simulation between two steps of its run loop.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Snapshot {
    pub config: Config,
    pub state: State,
    pub neighbours: NeighbourList,
    pub geometry: Geometry,
    pub rng: RngState,
    pub integrator: Carried,
    /// The externally applied load per sphere, if one was set.
    pub external: Option<Vec<[f64; 3]>>,
    pub step_count: u64,
    pub sphere_steps: u64,
    /// Events renumbered the spheres since the last neighbour-list build; some sphere moved
    /// more than skin/2 since it.
    pub topology_changed: bool,
    pub neighbours_stale: bool,
    pub max_speed_since_sample: f64,
    pub last_step_speed: f64,
    pub invasion: Option<Invasion>,
    pub founder_positions: Vec<(f64, f64)>,
    /// When the run loop takes its next sample (simulated h).
    pub next_sample_h: f64,
}

/// The position of the ChaCha8 stream: seed, stream and word position (portable: the same
/// numbers on every machine).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RngState {
    pub seed: [u8; 32],
    pub stream: u64,
    pub word_pos: u128,
}

impl RngState {
    pub fn of(rng: &ChaCha8Rng) -> Self {
        Self {
            seed: rng.get_seed(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos(),
        }
    }

    pub fn rng(&self) -> ChaCha8Rng {
        let mut r = ChaCha8Rng::from_seed(self.seed);
        r.set_stream(self.stream);
        r.set_word_pos(self.word_pos);
        r
    }
}

impl Snapshot {
    /// Whether the snapshot is one a run could have produced, as far as the next steps rely on
    /// it (array lengths, cells as contiguous runs of their spheres, indices in range), so that
    /// restoring a damaged one is an error, never a panic. An error says what is wrong.
    pub fn check(&self) -> Result<(), String> {
        self.config
            .validate()
            .map_err(|e| format!("its configuration is invalid: {e}"))?;
        let s = &self.state;
        let n = s.spheres();
        let per_sphere = [&s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.fx, &s.fy, &s.fz];
        if per_sphere.iter().any(|v| v.len() != n) || s.owner.len() != n {
            return Err("the sphere arrays differ in length".into());
        }
        let c = s.cells();
        if [s.count.len(), s.id.len(), s.parent.len(), s.founder.len()]
            .iter()
            .any(|&l| l != c)
            || [&s.rest_length, &s.growth_rate, &s.birth_time]
                .iter()
                .any(|v| v.len() != c)
        {
            return Err("the cell arrays differ in length".into());
        }
        let mut next = 0usize;
        for k in 0..c {
            let (f, m) = (s.first[k] as usize, s.count[k] as usize);
            if f != next || m < 2 || f + m > n {
                return Err(format!(
                    "cell {k} is not a run of at least two spheres after the previous cell"
                ));
            }
            if s.owner[f..f + m].iter().any(|&o| o as usize != k) {
                return Err(format!("a sphere of cell {k} names another owner"));
            }
            next = f + m;
        }
        if next != n {
            return Err("some spheres belong to no cell".into());
        }
        let nl = &self.neighbours;
        nl.check()?;
        let d = &self.config;
        if nl.contact != d.cell.diameter || nl.skin != d.dynamics.neighbour_skin {
            return Err("the neighbour list's range is not the configuration's".into());
        }
        // Until the next rebuild the list must index these spheres (a rebuild comes first when
        // events renumbered them).
        if !self.topology_changed && nl.of_len() != n {
            return Err("the neighbour list is not of these spheres".into());
        }
        self.geometry.check(c)?;
        if let Some(e) = &self.external {
            if e.len() != n {
                return Err("the external load is not one per sphere".into());
            }
        }
        if !(1..=2).contains(&self.founder_positions.len()) {
            return Err("a colony has one or two founders".into());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_config() -> Config {
        let mut c = Config::default();
        c.run.max_cells = 6;
        c
    }

    /// Bit patterns of everything a run reports and of the state.
    fn fingerprint(sim: &Simulation) -> Vec<u64> {
        let s = &sim.state;
        let mut v: Vec<u64> = [&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz]
            .iter()
            .flat_map(|a| a.iter().map(|x| x.to_bits()))
            .collect();
        v.extend(s.rest_length.iter().map(|x| x.to_bits()));
        v.extend(s.growth_rate.iter().map(|x| x.to_bits()));
        v.push(sim.step_count);
        v.push(s.time.to_bits());
        v
    }

    /// The oracle of the snapshot: restored at points of a run from one to three cells (right
    /// after sphere insertions and a division, whose renumbering waits for the next rebuild;
    /// right after neighbour-list rebuilds; and at fixed steps), the run goes on bit for bit as
    /// the one never stopped.
    #[test]
    fn a_restored_run_continues_bit_for_bit() {
        restores_bit_for_bit(small_config(), 40_009, 500);
    }

    /// The same oracle for the mass-free scheme, whose adaptive step is carried.
    #[test]
    fn a_restored_overdamped_run_continues_bit_for_bit() {
        let mut c = crate::Preset::Overdamped.config();
        c.run.max_cells = 6;
        restores_bit_for_bit(c, 97, 50);
    }

    fn restores_bit_for_bit(config: Config, every: u64, more: u64) {
        let mut a = Simulation::new(config).unwrap();
        let (mut snaps, mut after_event, mut after_rebuild, mut after_division) =
            (Vec::new(), 0, 0, 0);
        while a.state.cells() < 3 {
            let (builds, cells) = (a.neighbours.builds, a.state.cells());
            let events = a.step().any();
            let rebuilt = a.neighbours.builds > builds;
            let division = a.state.cells() > cells;
            if (events && after_event < 2)
                || division
                || (rebuilt && after_rebuild < 2)
                || a.step_count.is_multiple_of(every)
            {
                after_event += events as usize;
                after_rebuild += rebuilt as usize;
                after_division += division as usize;
                snaps.push(a.snapshot());
            }
        }
        let end = a.step_count + more;
        while a.step_count < end {
            a.step();
        }
        assert!(after_event >= 2 && after_rebuild >= 2 && after_division == 2);
        assert!(snaps.iter().any(|s| s.topology_changed));
        for snap in snaps {
            let mut b = Simulation::restore(snap).unwrap();
            while b.step_count < end {
                b.step();
            }
            assert_eq!(fingerprint(&a), fingerprint(&b));
        }
    }

    fn error_of(s: Snapshot) -> String {
        match Simulation::restore(s) {
            Ok(_) => panic!("a damaged snapshot was restored"),
            Err(e) => e,
        }
    }

    #[test]
    fn a_damaged_snapshot_is_an_error_not_a_panic() {
        let mut sim = Simulation::new(small_config()).unwrap();
        for _ in 0..50 {
            sim.step();
        }
        let good = sim.snapshot();
        let mut s = good.clone();
        s.state.x.pop();
        assert!(error_of(s).contains("sphere arrays"));
        let mut s = good.clone();
        s.state.count[0] = 1;
        error_of(s);
        let mut s = good.clone();
        s.integrator.scheme = "other".into();
        assert!(error_of(s).contains("scheme"));
        let mut s = good.clone();
        s.integrator.reals.values_mut().for_each(|v| {
            v.pop();
        });
        error_of(s);
        let mut s = good;
        s.geometry.cell_disk.push(0);
        assert!(error_of(s).contains("geometry"));
    }
}
