//! What the server publishes: the face at one simulated instant, formed on the simulation
//! thread and copied into the address space on the server's.

use crate::face::cycle::Phase;
use crate::face::output::phase_code;
use crate::face::world::PITCH_M;
use crate::face::FaceSim;

/// RSSStateEnum (OPC 40565-2): UNDEFINED.
pub const RSS_UNDEFINED: i32 = 0;
/// RSSStateEnum: ONGOING.
pub const RSS_ONGOING: i32 = 1;
/// RSSStateEnum: FINISHED.
pub const RSS_FINISHED: i32 = 3;
/// ShearerDirectionEnum (OPC 40561-2): STOP.
pub const SHEARER_STOP: i32 = 0;
/// ShearerDirectionEnum: RIGHT (towards the higher shield numbers, as facetwin's shearer runs).
pub const SHEARER_RIGHT: i32 = 2;

/// One shield at the snapshot's instant.
#[derive(Debug, Clone, PartialEq)]
pub struct ShieldSnapshot {
    /// Its phase ("set", "setting", "lowering", "pulling", "pushing").
    pub phase: &'static str,
    /// The phase as `face_timeseries.csv` codes it (0 set, 1 setting, 2 lowering, 3 pulling,
    /// 4 pushing).
    pub phase_code: u8,
    /// Each leg's cap-side pressure [Pa].
    pub leg_pressures_pa: [f64; 2],
    /// The ram's stroke [m].
    pub ram_stroke_m: f64,
    /// The ram's valve command [V].
    pub ram_command_v: f64,
    /// The ram's tracking error (stroke − reference, e = q − r) [m].
    pub tracking_error_m: f64,
    /// The base's and the pan's offsets from the face line [m] (see
    /// [`FaceSim::line_offsets_m`]).
    pub line_offsets_m: (f64, f64),
    /// The outside alignment's offset in force for its current or last advance [m].
    pub alignment_offset_m: f64,
}

/// The face at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceSnapshot {
    /// Simulated time [s].
    pub time_s: f64,
    /// RoofSupportSystemType's ShieldAdvanceState (RSSStateEnum).
    pub shield_advance_state: i32,
    /// RoofSupportSystemType's AFCPushState (RSSStateEnum).
    pub afc_push_state: i32,
    /// The shearer's position along the face from shield 1's centre [m].
    pub shearer_position_m: f64,
    /// Its driving direction (ShearerDirectionEnum).
    pub shearer_direction: i32,
    /// The last alignment sequence number the face took.
    pub sequence_number: Option<u16>,
    /// Every shield, shield k at index k − 1.
    pub shields: Vec<ShieldSnapshot>,
}

impl FaceSnapshot {
    /// The face `sim` now.
    pub fn of(sim: &FaceSim) -> Self {
        let t = sim.time_s();
        let adv = &sim.cfg.advance;
        let seq = &sim.sequencer;
        let phases: Vec<Phase> = sim.cycles.iter().map(|c| c.phase).collect();
        let any = |p: &[Phase]| phases.iter().any(|x| p.contains(x));
        let advancing = seq.active_group.is_some() || any(&[Phase::Lowering, Phase::Pulling]);
        let advanced = seq.cycles_done > 0 || seq.next_group > 0;
        let shield_advance_state = if advancing {
            RSS_ONGOING
        } else if advanced {
            RSS_FINISHED
        } else {
            RSS_UNDEFINED
        };
        let pushed = seq.cycles_done > 0 || sim.cycles.iter().any(|c| c.pushed_this_cycle);
        let afc_push_state = if any(&[Phase::Pushing]) {
            RSS_ONGOING
        } else if pushed {
            RSS_FINISHED
        } else {
            RSS_UNDEFINED
        };
        let shearer = seq.shearer_support(adv, t, PITCH_M);
        let cutting = seq.cycles_done < adv.cycles
            && t >= seq.cycle_start_s
            && shearer <= adv.last_support as f64;
        let shields = (0..sim.cfg.supports)
            .map(|i| {
                let s = sim.sample(i);
                ShieldSnapshot {
                    phase: s.phase.as_str(),
                    phase_code: phase_code(s.phase),
                    leg_pressures_pa: s.leg_caps_pa,
                    ram_stroke_m: s.ram_stroke_m,
                    ram_command_v: s.ram_command_v,
                    tracking_error_m: s.ram_error_m,
                    line_offsets_m: sim.line_offsets_m(i),
                    alignment_offset_m: sim.alignment_offset_m(i).1,
                }
            })
            .collect();
        Self {
            time_s: t,
            shield_advance_state,
            afc_push_state,
            shearer_position_m: shearer * PITCH_M,
            shearer_direction: if cutting { SHEARER_RIGHT } else { SHEARER_STOP },
            sequence_number: sim.alignment_sequence_number(),
            shields,
        }
    }
}
