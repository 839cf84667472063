//! Faults the emulator can inject, each from a plant time on: written `KIND@T_S[:ARG]` on the
//! command line (`drop@2.0`, `drop@2.0:0.1`, `delay@2.0:0.05`, `freeze@2.0:1`, `disconnect@2.0`).
//!
//! - `drop@T[:D]`: from T (for D seconds, or for ever) requests get no reply and are not
//!   applied — a hung device.
//! - `delay@T:X[:D]`: from T (for D seconds, or for ever) every reply comes X seconds late (the
//!   request is applied on arrival).
//! - `freeze@T:I`: from T the position register of cylinder I (from 1) stops updating.
//! - `disconnect@T`: at T the server closes every connection and stops listening.
//!
//! T and D are at most [`MAX_DURATION_S`] (a day), X at most [`MAX_REPLY_DELAY_S`].

use super::map::MAX_TIMEOUT_S;
use crate::scenario::MAX_CYLINDERS;
use crate::scenario::MAX_DURATION_S;
use std::str::FromStr;

/// Longest extra reply delay a fault (or the emulator's `--latency-ms`) may add [s]: the
/// longest reply timeout a channel map takes; a longer delay tests nothing more than a dropped
/// reply (`drop@T`) does.
pub const MAX_REPLY_DELAY_S: f64 = MAX_TIMEOUT_S;

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultKind {
    /// No replies.
    Drop {
        /// For how long [s] (`None`: for ever).
        duration_s: Option<f64>,
    },
    /// Late replies.
    Delay {
        /// Extra reply delay [s].
        delay_s: f64,
        /// For how long [s] (`None`: for ever).
        duration_s: Option<f64>,
    },
    /// A position register stops updating.
    Freeze {
        /// Cylinder (from 1).
        cylinder: usize,
    },
    /// Connections closed, listener gone.
    Disconnect,
}

/// A fault and when it starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// Plant time at which it starts [s].
    pub at_s: f64,
    /// What.
    pub kind: FaultKind,
}

impl Fault {
    /// True when the fault is in force at plant time `t_s`.
    pub fn active(&self, t_s: f64) -> bool {
        let dur = match self.kind {
            FaultKind::Drop { duration_s } | FaultKind::Delay { duration_s, .. } => duration_s,
            _ => None,
        };
        t_s >= self.at_s && dur.is_none_or(|d| t_s < self.at_s + d)
    }
}

/// A fault spec that does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("fault `{spec}`: {message} (expected drop@T[:D], delay@T:X[:D], freeze@T:CYLINDER or disconnect@T)")]
pub struct FaultParseError {
    /// The spec as given.
    pub spec: String,
    /// What is wrong.
    pub message: String,
}

impl FromStr for Fault {
    type Err = FaultParseError;

    fn from_str(spec: &str) -> Result<Self, Self::Err> {
        let fail = |m: &str| FaultParseError {
            spec: spec.to_string(),
            message: m.to_string(),
        };
        let (kind, rest) = spec.split_once('@').ok_or_else(|| fail("missing `@T`"))?;
        let mut parts = rest.split(':');
        let num = |s: Option<&str>, what: &str, max: f64| -> Result<Option<f64>, FaultParseError> {
            match s {
                None => Ok(None),
                Some(s) => match s.parse::<f64>() {
                    Ok(v) if v.is_finite() && (0.0..=max).contains(&v) => Ok(Some(v)),
                    _ => Err(fail(&format!(
                        "{what} `{s}` is not a number from 0 to {max} s"
                    ))),
                },
            }
        };
        let at_s =
            num(parts.next(), "time", MAX_DURATION_S)?.ok_or_else(|| fail("missing time"))?;
        let a = parts.next();
        let b = parts.next();
        if parts.next().is_some() {
            return Err(fail("too many `:` fields"));
        }
        let kind = match kind {
            "drop" if b.is_none() => FaultKind::Drop {
                duration_s: num(a, "duration", MAX_DURATION_S)?,
            },
            "delay" => FaultKind::Delay {
                delay_s: num(a, "delay", MAX_REPLY_DELAY_S)?
                    .ok_or_else(|| fail("missing the delay X"))?,
                duration_s: num(b, "duration", MAX_DURATION_S)?,
            },
            "freeze" if b.is_none() => {
                let c = a
                    .and_then(|s| s.parse::<usize>().ok())
                    .filter(|c| (1..=MAX_CYLINDERS).contains(c))
                    .ok_or_else(|| {
                        fail(&format!("needs the cylinder number (1 to {MAX_CYLINDERS})"))
                    })?;
                FaultKind::Freeze { cylinder: c }
            }
            "disconnect" if a.is_none() => FaultKind::Disconnect,
            _ => return Err(fail("unknown kind or wrong number of fields")),
        };
        Ok(Self { at_s, kind })
    }
}
