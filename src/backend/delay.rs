//! The computation delay of a simulated backend: u_applied,i(k) = u_i(k − d), zeros before the
//! first d commands (d = the scenario's `computation_delay_samples`).

use std::collections::VecDeque;

/// One delay line of d samples per cylinder.
#[derive(Debug, Clone)]
pub struct DelayLine {
    queues: Vec<VecDeque<f64>>,
    delay: usize,
}

impl DelayLine {
    /// `cylinders` lines of `delay` samples, holding zeros.
    pub fn new(cylinders: usize, delay: usize) -> Self {
        Self {
            queues: (0..cylinders)
                .map(|_| VecDeque::from(vec![0.0; delay]))
                .collect(),
            delay,
        }
    }

    /// Put cylinder `i`'s command of this sample in; the command applied now comes out.
    pub fn push(&mut self, i: usize, command_v: f64) -> f64 {
        if self.delay == 0 {
            return command_v;
        }
        let q = &mut self.queues[i];
        q.push_back(command_v);
        q.pop_front().unwrap_or(0.0)
    }

    /// Every pending command to 0 V (the safe state).
    pub fn clear(&mut self) {
        for q in &mut self.queues {
            q.iter_mut().for_each(|x| *x = 0.0);
        }
    }
}
