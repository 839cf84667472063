//! Face straightness: how far a line of points (pan or base centres in the horizontal plane)
//! departs from the head–tail line (through its first and last point) and from its
//! least-squares line. Points are (y along the face, x towards the coal) in metres; results in
//! millimetres at the user-facing edge.

use serde::Serialize;

/// Deviations of one line of points [mm].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Straightness {
    /// max |deviation| from the head–tail line [mm].
    pub head_tail_max_mm: f64,
    /// RMS deviation from the head–tail line [mm].
    pub head_tail_rms_mm: f64,
    /// max |deviation| from the least-squares line [mm].
    pub lsq_max_mm: f64,
    /// RMS deviation from the least-squares line [mm].
    pub lsq_rms_mm: f64,
}

/// Least-squares line x = a + b·y through the points; returns (a, b).
pub fn lsq_line(points: &[(f64, f64)]) -> (f64, f64) {
    let n = points.len() as f64;
    if points.len() < 2 {
        return (points.first().map_or(0.0, |p| p.1), 0.0);
    }
    let my = points.iter().map(|p| p.0).sum::<f64>() / n;
    let mx = points.iter().map(|p| p.1).sum::<f64>() / n;
    let syy: f64 = points.iter().map(|p| (p.0 - my).powi(2)).sum();
    let syx: f64 = points.iter().map(|p| (p.0 - my) * (p.1 - mx)).sum();
    let b = if syy > 0.0 { syx / syy } else { 0.0 };
    (mx - b * my, b)
}

/// Signed offsets of each point from the least-squares line, measured along x [m].
pub fn lsq_offsets_m(points: &[(f64, f64)]) -> Vec<f64> {
    let (a, b) = lsq_line(points);
    points.iter().map(|p| p.1 - (a + b * p.0)).collect()
}

fn max_rms(dev: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = dev.clone().count().max(1) as f64;
    let max = dev.clone().fold(0.0f64, |m, d| m.max(d.abs()));
    let rms = (dev.map(|d| d * d).sum::<f64>() / n).sqrt();
    (max, rms)
}

/// Straightness of a line of points.
pub fn straightness(points: &[(f64, f64)]) -> Straightness {
    if points.len() < 2 {
        return Straightness::default();
    }
    let (h, t) = (points[0], points[points.len() - 1]);
    let slope = if t.0 != h.0 {
        (t.1 - h.1) / (t.0 - h.0)
    } else {
        0.0
    };
    let ht = points.iter().map(|p| p.1 - (h.1 + slope * (p.0 - h.0)));
    let (ht_max, ht_rms) = max_rms(ht);
    let offsets = lsq_offsets_m(points);
    let (lsq_max, lsq_rms) = max_rms(offsets.iter().copied());
    Straightness {
        head_tail_max_mm: ht_max * 1e3,
        head_tail_rms_mm: ht_rms * 1e3,
        lsq_max_mm: lsq_max * 1e3,
        lsq_rms_mm: lsq_rms * 1e3,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_straight_slanted_line_is_straight_and_a_kink_is_measured() {
        let line: Vec<(f64, f64)> = (0..10)
            .map(|i| (i as f64 * 1.5, 0.2 + 0.01 * i as f64))
            .collect();
        let s = straightness(&line);
        assert!(s.head_tail_max_mm < 1e-9 && s.lsq_max_mm < 1e-9);
        let mut kinked = line.clone();
        kinked[5].1 += 0.004;
        let s = straightness(&kinked);
        assert!((s.head_tail_max_mm - 4.0).abs() < 1e-9);
        assert!(s.lsq_max_mm > 3.0 && s.lsq_max_mm < 4.0);
    }
}
