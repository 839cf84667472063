//! sin and cos together as an inlinable function: the disturbance phasor of every plant
//! interval starts from one, so the library call (and its register spills around the call)
//! would otherwise be a sixth of a short interval.
//!
//! Reduction: n = round(x·2/π), r = x − n·π/2 with π/2 split Cody–Waite style into three
//! parts (the first two with trailing zero bits, so n·part is exact for |n| < 2²⁰), which
//! leaves |r| ≤ π/4 to within 10⁻²⁰. sin r and cos r are the minimax polynomials of fdlibm's
//! kernels (degree 13 and 14; error below 2⁻⁵⁸ on [−π/4, π/4]), and n mod 4 picks the quadrant.
//! The result is within 1–2 units in the last place of the library's; for |x| ≥ 2¹⁹·π/2 (and
//! NaN, ±∞) it defers to the library.

use super::ROUND_TO_INTEGER as ROUNDING;

/// 2/π.
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;
/// π/2, first 33 bits.
const PIO2_1: f64 = 1.5707963267341256;
/// π/2 − PIO2_1, next 33 bits.
const PIO2_2: f64 = 6.077100506303966e-11;
/// π/2 − PIO2_1 − PIO2_2.
const PIO2_3: f64 = 2.0222662487959506e-21;
/// Largest |x| reduced here: 2¹⁹·π/2.
const LIMIT: f64 = 823_549.664_582_643_5;

const S1: f64 = -0.16666666666666632;
const S2: f64 = 0.00833333333332249;
const S3: f64 = -0.0001984126982985795;
const S4: f64 = 2.7557313707070068e-06;
const S5: f64 = -2.5050760253406863e-08;
const S6: f64 = 1.58969099521155e-10;

const C1: f64 = 0.0416666666666666;
const C2: f64 = -0.001388888888887411;
const C3: f64 = 2.480158728947673e-05;
const C4: f64 = -2.7557314351390663e-07;
const C5: f64 = 2.087572321298175e-09;
const C6: f64 = -1.1359647557788195e-11;

/// (sin x, cos x) (module doc).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // (the comparison also fails for NaN)
    if !in_range(x) {
        return x.sin_cos();
    }
    let shifted = x * TWO_OVER_PI + ROUNDING;
    let quadrant = shifted.to_bits() & 3;
    let n = shifted - ROUNDING;
    let r = ((x - n * PIO2_1) - n * PIO2_2) - n * PIO2_3;
    let z = r * r;
    let sin = r + (z * r) * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let poly = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let half = 0.5 * z;
    let w = 1.0 - half;
    let cos = w + (((1.0 - w) - half) + z * poly);
    match quadrant {
        0 => (sin, cos),
        1 => (cos, -sin),
        2 => (-sin, -cos),
        _ => (-cos, sin),
    }
}

/// Whether x lies where the reduction of [`sin_cos`] holds (false for NaN).
#[inline(always)]
fn in_range(x: f64) -> bool {
    x.abs() < LIMIT
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(got: f64, want: f64) -> f64 {
        // measured against the larger of |want| and the smallest normal scale near zero
        (got - want).abs() / (want.abs().max(1e-300) * f64::EPSILON)
    }

    #[test]
    fn matches_the_library_to_a_few_ulp() {
        let mut worst: f64 = 0.0;
        let mut x = -2000.0;
        while x < 2000.0 {
            let (s, c) = sin_cos(x);
            let (ws, wc) = x.sin_cos();
            // absolute error near the zeros, where the relative error is meaningless
            assert!((s - ws).abs() < 4.0 * f64::EPSILON, "sin {x}");
            assert!((c - wc).abs() < 4.0 * f64::EPSILON, "cos {x}");
            if ws.abs() > 0.1 {
                worst = worst.max(ulps(s, ws));
            }
            if wc.abs() > 0.1 {
                worst = worst.max(ulps(c, wc));
            }
            x += 0.013_579_1;
        }
        for k in 0..2000 {
            let x = 8e5 * k as f64 / 2000.0 + 0.123;
            let ((s, c), (ws, wc)) = (sin_cos(x), x.sin_cos());
            assert!((s - ws).abs() < 4.0 * f64::EPSILON, "sin {x}");
            assert!((c - wc).abs() < 4.0 * f64::EPSILON, "cos {x}");
        }
        assert!(worst < 3.0, "worst {worst} ulp");
    }

    #[test]
    fn small_arguments_and_edges() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(1e-9);
        assert_eq!((s, c), (1e-9, 1.0));
        let (s, c) = sin_cos(1e7);
        assert_eq!((s, c), 1e7f64.sin_cos());
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, _) = sin_cos(f64::INFINITY);
        assert!(s.is_nan());
    }
}
