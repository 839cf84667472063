//! Pacing the loop: a simulated clock (no waiting: simulated time is k·T) and a real-time
//! clock on the monotonic clock ([`std::time::Instant`]) for hardware, which records each
//! cycle's timing.
//!
//! Real-time schedule: deadline_k = t_0 + k·T (absolute, so errors never accumulate). The clock
//! sleeps until `spin_s` before the deadline and spins the rest. Per cycle it records
//! - period_s(k) = wake_k − wake_(k−1) and jitter_s(k) = period_s(k) − T (signed) [s];
//! - lateness_s(k) = wake_k − deadline_k [s];
//! - latency_s(k) = write_done_k − read_start_k, the read → write latency [s];
//! - missed(k): the cycle's write finished after deadline_(k+1), or it woke a period late.
//!
//! Overruns: a sample whose whole period has passed before the loop could wait for it is not
//! run late, back-to-back with the next: the clock skips to the next deadline still ahead and
//! says which sample that is ([`Wake::slot`]), so the loop runs on the schedule again and the
//! controllers are told how many periods were missed ([`crate::control::Controller::skip`]).
//! `skipped(k)` counts them.

use std::time::{Duration, Instant};

/// One cycle's timing (see the module doc for the definitions).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CycleTiming {
    /// Wake time since the loop started [s].
    pub wake_s: f64,
    /// Time since the previous wake [s] (T for the first cycle).
    pub period_s: f64,
    /// period_s − T [s].
    pub jitter_s: f64,
    /// Wake time − deadline [s].
    pub lateness_s: f64,
    /// Read start → write done [s]; NaN when nothing was written.
    pub latency_s: f64,
    /// The cycle overran its deadline.
    pub missed: bool,
    /// Periods skipped before this cycle (its sample came that many periods after the one
    /// the loop asked for).
    pub skipped: usize,
}

/// The timing channels of a real-time run, one entry per cycle.
#[derive(Debug, Clone, Default)]
pub struct LoopTiming {
    /// Nominal period T [s].
    pub nominal_period_s: f64,
    /// Per-cycle values.
    pub cycles: Vec<CycleTiming>,
}

/// Percentile summary of one timing channel [s].
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct TimingSummary {
    /// Median.
    pub p50_s: f64,
    /// 99th percentile.
    pub p99_s: f64,
    /// Maximum.
    pub max_s: f64,
}

impl TimingSummary {
    /// p50 / p99 / max of `values` (NaN skipped); zeros when empty.
    pub fn of(values: impl Iterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.filter(|x| !x.is_nan()).collect();
        if v.is_empty() {
            return Self::default();
        }
        v.sort_by(f64::total_cmp);
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
        Self {
            p50_s: at(0.5),
            p99_s: at(0.99),
            max_s: v[v.len() - 1],
        }
    }
}

impl LoopTiming {
    /// |jitter| summary, skipping the first cycle (it has no previous wake).
    pub fn jitter_summary(&self) -> TimingSummary {
        TimingSummary::of(self.cycles.iter().skip(1).map(|c| c.jitter_s.abs()))
    }

    /// Read → write latency summary.
    pub fn latency_summary(&self) -> TimingSummary {
        TimingSummary::of(self.cycles.iter().map(|c| c.latency_s))
    }

    /// Number of missed deadlines.
    pub fn missed(&self) -> usize {
        self.cycles.iter().filter(|c| c.missed).count()
    }

    /// Number of periods skipped after overruns.
    pub fn skipped(&self) -> usize {
        self.cycles.iter().map(|c| c.skipped).sum()
    }

    /// The most periods in a row that overran or were skipped, as the watchdog counts them
    /// against `[watchdog] max_overruns` (before each cycle's check: the run so far plus the
    /// periods skipped to reach it).
    pub fn longest_overrun_run(&self) -> usize {
        let (mut run, mut longest) = (0, 0);
        for c in &self.cycles {
            run += c.skipped;
            longest = longest.max(run);
            run = if c.missed { run + 1 } else { 0 };
        }
        longest
    }

    /// Write `loop_timing.csv`: `cycle, wake_s, period_s, jitter_s, lateness_s, latency_s,
    /// missed_deadline` (0/1), `skipped_periods`; a latency of a cycle that wrote nothing is an
    /// empty field.
    pub fn write_csv(&self, path: &std::path::Path) -> Result<(), crate::output::OutputError> {
        let mut t = crate::output::CsvTable::create(
            path,
            [
                "cycle",
                "wake_s",
                "period_s",
                "jitter_s",
                "lateness_s",
                "latency_s",
                "missed_deadline",
                "skipped_periods",
            ],
        )?;
        for (k, c) in self.cycles.iter().enumerate() {
            t.int(k)?;
            for v in [c.wake_s, c.period_s, c.jitter_s, c.lateness_s, c.latency_s] {
                t.f64(v)?;
            }
            t.int(u8::from(c.missed))?;
            t.int(c.skipped)?;
            t.end_row()?;
        }
        t.flush()
    }
}

/// Which sample the loop woke for, and when.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wake {
    /// The sample k (t = k·T): the one asked for, or a later one when its period had already
    /// passed (an overrun).
    pub slot: usize,
    /// Time since the loop started [s].
    pub wake_s: f64,
}

/// How the loop waits for its next sample.
pub trait Pacer {
    /// The loop starts now (sample 0 is due at once).
    fn start(&mut self) {}
    /// Wait for sample `k` (t = k·T), or for the next one still ahead when k's period has
    /// passed already.
    fn wait_for(&mut self, k: usize) -> Wake;
    /// Time since the loop started, now [s].
    fn now_s(&self) -> f64;
    /// Record the cycle of sample `k` that woke at `wake_s`: read started at `read_start_s`,
    /// write finished at `write_done_s` (`None`: nothing written), `skipped` periods before
    /// it. Returns whether it overran (missed its deadline).
    fn end_cycle(
        &mut self,
        k: usize,
        wake_s: f64,
        read_start_s: f64,
        write_done_s: Option<f64>,
        skipped: usize,
    ) -> bool;
    /// The timing recorded so far (`None` for simulated time).
    fn timing(&self) -> Option<&LoopTiming>;
}

/// Simulated time: sample k is at k·T, no waiting, nothing recorded.
#[derive(Debug, Clone, Copy)]
pub struct SimulatedClock {
    /// T [s].
    pub period_s: f64,
}

impl Pacer for SimulatedClock {
    fn wait_for(&mut self, k: usize) -> Wake {
        Wake {
            slot: k,
            wake_s: k as f64 * self.period_s,
        }
    }
    fn now_s(&self) -> f64 {
        0.0
    }
    fn end_cycle(&mut self, _: usize, _: f64, _: f64, _: Option<f64>, _: usize) -> bool {
        false
    }
    fn timing(&self) -> Option<&LoopTiming> {
        None
    }
}

/// Fixed-rate pacing on the monotonic clock.
#[derive(Debug, Clone)]
pub struct RealTimeClock {
    start: Instant,
    period_s: f64,
    spin_s: f64,
    last_wake_s: Option<f64>,
    timing: LoopTiming,
}

impl RealTimeClock {
    /// Start the clock now with period `period_s` [s]; spin (busy-wait) the last `spin_s` [s]
    /// before each deadline for a tighter wake-up (0 = sleep only).
    pub fn start(period_s: f64, spin_s: f64) -> Self {
        Self {
            start: Instant::now(),
            period_s,
            spin_s: spin_s.max(0.0),
            last_wake_s: None,
            timing: LoopTiming {
                nominal_period_s: period_s,
                cycles: Vec::new(),
            },
        }
    }

    /// The recorded timing, taken out of the clock.
    pub fn into_timing(self) -> LoopTiming {
        self.timing
    }
}

impl Pacer for RealTimeClock {
    fn start(&mut self) {
        self.start = Instant::now();
        self.last_wake_s = None;
        self.timing.cycles.clear();
    }

    fn wait_for(&mut self, k: usize) -> Wake {
        let t = self.period_s;
        let now = self.now_s();
        // Sample k's whole period has passed: run the next sample still ahead, on time.
        let k = if now > k as f64 * t + t {
            (now / t).floor() as usize + 1
        } else {
            k
        };
        let deadline = k as f64 * t;
        let sleep_until = deadline - self.spin_s;
        if sleep_until > now {
            std::thread::sleep(Duration::from_secs_f64(sleep_until - now));
        }
        while self.now_s() < deadline {
            std::hint::spin_loop();
        }
        Wake {
            slot: k,
            wake_s: self.now_s(),
        }
    }

    fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    fn end_cycle(
        &mut self,
        k: usize,
        wake_s: f64,
        read_start_s: f64,
        write_done_s: Option<f64>,
        skipped: usize,
    ) -> bool {
        let t = self.period_s;
        let deadline = k as f64 * t;
        let period_s = self.last_wake_s.map_or(t, |w| wake_s - w);
        self.last_wake_s = Some(wake_s);
        let done = write_done_s.unwrap_or_else(|| self.now_s());
        self.timing.cycles.push(CycleTiming {
            wake_s,
            period_s,
            jitter_s: period_s - t,
            lateness_s: wake_s - deadline,
            latency_s: write_done_s.map_or(f64::NAN, |w| w - read_start_s),
            missed: done > deadline + t || wake_s - deadline > t,
            skipped,
        });
        self.timing.cycles.last().is_some_and(|c| c.missed)
    }

    fn timing(&self) -> Option<&LoopTiming> {
        Some(&self.timing)
    }
}
