//! Face alignment (the **sequence** phase's survey and correction moves): at the end of a pull
//! or a push, the surveyed base or pan [m] against its line, one step on per cycle, and a
//! correction move of the ram where it falls short (see
//! [`crate::face::config::AlignmentConfig`]).
//!
//! An outside face-alignment system (OPC 40569-1 §4.2.6: it computes one offset per shield
//! after a shear and increments its sequence number) hands its offsets in with
//! [`FaceSim::set_alignment_offsets`]. Each shield takes its offset o_i [m] at the start of its
//! next advance (its lowering) and keeps it until the one after: its line is then
//!
//!   x_line,i = x_built,i + (cycles + 1)·step + o_i,
//!
//! for the base and for the pan alike, x_built,i where the face was built. With the alignment
//! on, the survey closes the advance on that line; without it, the pull and the push move by
//! step + (o_i − o_i,before) instead of by one step.

use super::{FaceSim, MOVE_SETTLE_S};
use crate::face::cycle::Phase;
use rand::Rng;

/// The offsets of an outside alignment system, one per support (module doc) [m].
#[derive(Debug, Clone, Default)]
pub(super) struct AlignmentOffsets {
    /// The last CurrentSequenceNumber handed in.
    pub(super) sequence_number: Option<u16>,
    /// Asked for, taken at the start of each support's next advance.
    pub(super) requested_m: Vec<f64>,
    /// In force for the support's current (or last) advance.
    pub(super) applied_m: Vec<f64>,
    /// What the offset in force changed by when it was taken.
    pub(super) change_m: Vec<f64>,
}

impl AlignmentOffsets {
    /// No offsets for `n` supports.
    pub(super) fn new(n: usize) -> Self {
        Self {
            sequence_number: None,
            requested_m: vec![0.0; n],
            applied_m: vec![0.0; n],
            change_m: vec![0.0; n],
        }
    }
}

/// What the face alignment wants of a support at the end of its pull or push.
enum Correction {
    /// Nothing: on its line, out of corrections, or alignment off.
    None,
    /// A neighbour is making its correction move.
    Wait,
    /// A correction move of `correction_gain` × the surveyed shortfall [m] (the base's or
    /// the pan's, > 0 when short of its line).
    Move(f64),
}

impl FaceSim {
    /// The survey of support `i`: (base x, pan x) [m] with the alignment's noise.
    pub(super) fn survey(&mut self, i: usize) -> (f64, f64) {
        let s = self.sample(i);
        let e = self.cfg.alignment.survey_noise_m;
        if e > 0.0 {
            let db = self.survey_rng.random_range(-e..=e);
            let dp = self.survey_rng.random_range(-e..=e);
            (s.base_x_m + db, s.pan_x_m + dp)
        } else {
            (s.base_x_m, s.pan_x_m)
        }
    }

    /// Where support `i`'s base and pan belong at the end of the current cycle: the line the
    /// face was built on, one step on per cycle, and the offset the support took at the start
    /// of its advance (module doc) [m].
    pub(super) fn alignment_target(&self, i: usize) -> (f64, f64) {
        let on = (self.sequencer.cycles_done + 1) as f64 * self.cfg.advance.step_m
            + self.offsets.applied_m[i];
        let (base, pan) = self.alignment_home[i];
        (base + on, pan + on)
    }

    /// Hand in an outside alignment system's offsets: `sequence_number` (its
    /// CurrentSequenceNumber) and (support index, offset o_i [m], > 0 towards the coal) pairs.
    /// Each listed support takes its offset at the start of its next advance; the others keep
    /// theirs. Indices past the face are left out (the caller checks them).
    pub fn set_alignment_offsets(&mut self, sequence_number: u16, offsets: &[(usize, f64)]) {
        let n = self.cfg.supports;
        let mut listed = Vec::new();
        for &(i, o_m) in offsets.iter().filter(|(i, o)| *i < n && o.is_finite()) {
            self.offsets.requested_m[i] = o_m;
            listed.push(format!("{i}: {:.1} mm", o_m * 1e3));
        }
        self.offsets.sequence_number = Some(sequence_number);
        self.events.push(format!(
            "{:.3} s: alignment sequence {sequence_number}: offsets of supports {}",
            self.time_s(),
            listed.join(", ")
        ));
    }

    /// The last sequence number handed in with [`FaceSim::set_alignment_offsets`].
    pub fn alignment_sequence_number(&self) -> Option<u16> {
        self.offsets.sequence_number
    }

    /// Support `i`'s offsets: (asked for, in force) [m] (module doc).
    pub fn alignment_offset_m(&self, i: usize) -> (f64, f64) {
        (self.offsets.requested_m[i], self.offsets.applied_m[i])
    }

    /// Support `i` starts its advance: it takes the offset asked for, and the change
    /// o_i − o_i,before [m] is kept for an advance without the survey.
    pub(super) fn take_offset(&mut self, i: usize) {
        let o = &mut self.offsets;
        o.change_m[i] = o.requested_m[i] - o.applied_m[i];
        o.applied_m[i] = o.requested_m[i];
    }

    /// Support `i`'s base and pan against the line the face was built on, moved on by one step
    /// for each advance (pull) or push it has made [m] (> 0 towards the coal).
    pub fn line_offsets_m(&self, i: usize) -> (f64, f64) {
        let c = &self.cycles[i];
        let done = self.sequencer.cycles_done as f64;
        let step = self.cfg.advance.step_m;
        let pulled = done + f64::from(u8::from(c.advanced_this_cycle));
        let pushed = done + f64::from(u8::from(c.pushed_this_cycle));
        let s = self.sample(i);
        let (base, pan) = self.alignment_home[i];
        (
            s.base_x_m - base - pulled * step,
            s.pan_x_m - pan - pushed * step,
        )
    }

    /// At the end of a pull (`pan` false) or a push (`pan` true): whether the alignment wants a
    /// correction move of support `i` (module doc of [`crate::face::config::AlignmentConfig`]).
    fn alignment_correction(&mut self, i: usize, t_s: f64, pan: bool) -> Correction {
        let a = self.cfg.alignment;
        if !a.enabled || self.cycles[i].corrections >= a.max_corrections {
            return Correction::None;
        }
        // A neighbour's correction drags a lowered base along, and a base still being set
        // along with it: one base moves at a time, and only beside set ones.
        let n = self.cfg.supports;
        let busy = |j: usize| {
            let c = &self.cycles[j];
            let correcting = c.corrections > 0
                && c.phase == Phase::Pulling
                && c.reference
                    .as_ref()
                    .is_some_and(|r| t_s < r.start_s + r.duration_s + MOVE_SETTLE_S);
            correcting || c.phase == Phase::Setting
        };
        if !pan && ((i > 0 && busy(i - 1)) || (i + 1 < n && busy(i + 1))) {
            return Correction::Wait;
        }
        let (base_x, pan_x) = self.survey(i);
        let (base_target, pan_target) = self.alignment_target(i);
        let shortfall = if pan {
            pan_target - pan_x
        } else {
            base_target - base_x
        };
        // A lowered base can only be pulled on: pushing the ram out moves the pan, not it.
        let wanted = if pan {
            shortfall.abs() > a.tolerance_m
        } else {
            shortfall > a.tolerance_m
        };
        if wanted {
            Correction::Move(a.correction_gain * shortfall)
        } else {
            Correction::None
        }
    }

    /// At the end of a pull (`pan` false) or a push (`pan` true): starts the correction move
    /// the alignment wants of support `i`, if any; true while the support is not done (a move
    /// started, or waiting for a neighbour's).
    pub(super) fn align(&mut self, i: usize, t_s: f64, pan: bool) -> bool {
        match self.alignment_correction(i, t_s, pan) {
            Correction::None => false,
            Correction::Wait => true,
            Correction::Move(stroke_m) => {
                // a pan short of its line: the ram extends that much; a base short of its
                // line: the ram retracts that much
                self.correct(i, if pan { stroke_m } else { -stroke_m }, t_s);
                true
            }
        }
    }

    /// A correction move of the ram by `stroke_m` [m], at the pull's speed or in the shortest
    /// correction time, under the pull's model (see [`FaceSim::pull_model`]) also where it
    /// moves a set support's pan: the pan's 1.5 t made those short moves ring (a 57 mm and a
    /// 220 mm error measured on the shipped face and on a 4-support one).
    fn correct(&mut self, i: usize, stroke_m: f64, t_s: f64) {
        let adv = &self.cfg.advance;
        let dur = (adv.pull_duration_s * stroke_m.abs() / adv.step_m)
            .max(self.cfg.alignment.correction_min_duration_s);
        self.cycles[i].corrections += 1;
        self.start_pull(i, stroke_m, dur, t_s);
    }
}
