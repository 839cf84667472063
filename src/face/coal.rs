//! Where the coal is: the cut wall ahead of the conveyor and the shearer cutting it, from the
//! sequencer's shearer position. The renderer draws both and the rerun log records them; the
//! physics does not see the coal (the supports meet only the floor and the roof).
//!
//! The wall stands [`WALL_CLEARANCE_M`] ahead of the pans' face-side edge as the face was built
//! (the conveyor pushed up to it); each pass of the shearer past a support cuts one advancing
//! step (`advance.step_m`) more at that support.

use super::config::FaceScenario;
use super::run::FaceSim;
use super::world::{PAN_OFFSET_M, PITCH_M};

/// The pan's face-side edge ahead of its centre [m] (`urdf/line_pan.urdf`: side wall at
/// x = 0.33 m, 0.14 m thick).
pub const PAN_FACE_SIDE_M: f64 = 0.40;
/// Gap between the pans' face-side edge and the uncut wall [m].
pub const WALL_CLEARANCE_M: f64 = 0.10;
/// Length of the drawn shearer body along the face [m].
pub const SHEARER_LENGTH_M: f64 = 4.0;

/// The uncut wall's x as the face was built [m]: pan centre (ram extended by one step plus its
/// reserve) + its face-side edge + the clearance.
pub fn initial_wall_x_m(cfg: &FaceScenario) -> f64 {
    PAN_OFFSET_M
        + cfg.advance.step_m
        + cfg.advance.ram_reserve_m
        + PAN_FACE_SIDE_M
        + WALL_CLEARANCE_M
}

/// The shearer's place along the face as a support index, held between the first and the last
/// advancing support (it waits at the tail end once its passes are done).
pub fn shearer_index(sim: &FaceSim) -> f64 {
    let a = &sim.cfg.advance;
    let passes_left = sim.sequencer.cycles_done < a.cycles;
    let s = if passes_left {
        sim.sequencer.shearer_support(a, sim.time_s(), PITCH_M)
    } else {
        a.last_support as f64
    };
    s.clamp(a.first_support as f64, a.last_support as f64)
}

/// The y of support index `s` (fractional) on this face [m].
pub fn support_y_m(sim: &FaceSim, s: f64) -> f64 {
    PITCH_M * (s - (sim.cfg.supports as f64 - 1.0) / 2.0)
}

/// The shearer's centre along the face [m].
pub fn shearer_y_m(sim: &FaceSim) -> f64 {
    support_y_m(sim, shearer_index(sim))
}

/// The wall's x at support `i` now [m]: the initial wall, one step further for every pass of the
/// shearer that has reached it.
pub fn wall_x_m(sim: &FaceSim, i: usize) -> f64 {
    let a = &sim.cfg.advance;
    let in_pass = sim.sequencer.cycles_done < a.cycles
        && sim.time_s() >= sim.sequencer.cycle_start_s
        && (a.first_support..=a.last_support).contains(&i)
        && sim.sequencer.shearer_support(a, sim.time_s(), PITCH_M) >= i as f64;
    let passes = sim.sequencer.cycles_done + usize::from(in_pass);
    initial_wall_x_m(&sim.cfg) + a.step_m * passes as f64
}

/// (y, x) of the wall in front of every support [m].
pub fn wall_line(sim: &FaceSim) -> Vec<(f64, f64)> {
    (0..sim.cfg.supports)
        .map(|i| (support_y_m(sim, i as f64), wall_x_m(sim, i)))
        .collect()
}

/// The shearer's x: the centre of the pan it rides on (the nearest support's) [m].
pub fn shearer_x_m(sim: &FaceSim) -> f64 {
    let i = (shearer_index(sim).round() as usize).min(sim.cfg.supports - 1);
    let pan = sim.face.supports[i].pan;
    f64::from(sim.face.world.bodies[pan].translation().x)
}
