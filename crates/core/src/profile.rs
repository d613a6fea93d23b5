//! The optional wall-clock profile of a step, phase by phase.

use std::time::Instant;

/// The phases of a step the optional wall-clock profile separates
/// (`Simulation::enable_profile`).
pub const PHASES: [&str; 7] = [
    "neighbour search",
    "hertz pairs",
    "cell loads, force pass, kick",
    "friction solve",
    "drift",
    "growth + events",
    "geometry",
];
/// Index of the neighbour search in [`PHASES`].
pub const PHASE_NEIGHBOURS: usize = 0;
/// Wall-clock nanoseconds per phase of [`PHASES`].
pub type PhaseTimes = [u64; PHASES.len()];

/// A stopwatch over the phases of a step: nothing when not profiling (reading the clock costs
/// about as much as a small colony's whole step).
pub struct Clock {
    times: PhaseTimes,
    t: Option<Instant>,
}

impl Clock {
    /// Starts now when `on`.
    #[inline]
    pub fn start(on: bool) -> Self {
        Self {
            times: [0; PHASES.len()],
            t: on.then(Instant::now),
        }
    }

    /// Adds the time since the last lap to phase `k`, and restarts.
    #[inline]
    pub fn lap(&mut self, k: usize) {
        if let Some(t0) = self.t.as_mut() {
            let now = Instant::now();
            self.times[k] += (now - *t0).as_nanos() as u64;
            *t0 = now;
        }
    }

    /// Adds the laps to `profile` (when profiling).
    #[inline]
    pub fn finish(self, profile: &mut Option<Box<PhaseTimes>>) {
        if let Some(p) = profile.as_mut() {
            for (a, b) in p.iter_mut().zip(self.times) {
                *a += b;
            }
        }
    }
}
