//! Real-time pacing of a face run (`facetwin run --pace FACTOR`): an observer that holds each
//! physics step back until the wall clock has caught up with the simulated time, so that a
//! client of the run (an OPC UA client, a person at the viewer) can follow it.
//!
//! After the step that reaches simulated time t [s], the run waits until the wall time since
//! the start is at least t / pace [s] (pace 1: real time; 2: twice as fast). A run slower than
//! that is never held back, and never catches up on its lag by running faster.

use super::output::FaceObserver;
use super::run::FaceSim;
use crate::output::OutputError;
use std::time::{Duration, Instant};

/// Holds a face run to `pace` simulated seconds per wall-clock second.
#[derive(Debug, Clone)]
pub struct Pacer {
    pace: f64,
    /// Wall time and simulated time [s] at the start.
    start: Option<(Instant, f64)>,
}

impl Pacer {
    /// `pace` simulated seconds per wall second (> 0; checked by the command line).
    pub fn new(pace: f64) -> Self {
        Self { pace, start: None }
    }

    /// How long to wait after `elapsed` wall time at simulated time `sim_s` since the start.
    fn wait(&self, elapsed: Duration, sim_s: f64) -> Option<Duration> {
        let due_s = sim_s / self.pace;
        let ahead_s = due_s - elapsed.as_secs_f64();
        (ahead_s > 0.0).then(|| Duration::from_secs_f64(ahead_s))
    }
}

impl FaceObserver for Pacer {
    fn start(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        self.start = Some((Instant::now(), sim.time_s()));
        Ok(())
    }

    fn log(&mut self, _sim: &FaceSim) -> Result<(), OutputError> {
        Ok(())
    }

    fn step(&mut self, sim: &FaceSim) -> Result<(), OutputError> {
        if let Some((wall0, sim0_s)) = self.start {
            if let Some(d) = self.wait(wall0.elapsed(), sim.time_s() - sim0_s) {
                std::thread::sleep(d);
            }
        }
        Ok(())
    }

    fn finish(&mut self, _sim: &FaceSim) -> Result<(), OutputError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_ahead_of_the_clock_waits_and_one_behind_does_not() {
        let p = Pacer::new(2.0);
        // 1 s simulated at pace 2 is due at 0.5 s of wall time
        let w = p.wait(Duration::from_millis(200), 1.0).expect("ahead");
        assert!((w.as_secs_f64() - 0.3).abs() < 1e-9);
        assert!(p.wait(Duration::from_millis(600), 1.0).is_none());
    }
}
