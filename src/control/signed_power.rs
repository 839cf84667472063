//! The signed fractional powers |x|^{p}·sign(x) of the differentiator's lines (eq 12), with the
//! exponents that occur for orders up to 3 (1/2, 2/3, 3/4) done without `powf`.
//!
//! |x|^{2/3} is the costly one: the library cube root is correctly rounded and several times
//! slower than a square root. Here it is a·y with y ≈ a^{−1/3} from a table and one high-order
//! correction step, division-free:
//!
//! a = s·2^{3q}, s ∈ [1, 8) (s = m·2^r, m the mantissa, r = e mod 3),
//! y_0 = T(r, top 7 bits of m)·2^{−q},  T ≈ s_mid^{−1/3} at the middle of the table cell,
//! d = 1 − a·y_0³ (|d| < 3.9·10⁻³),
//! a^{−1/3} = y_0·(1 − d)^{−1/3} = y_0·(1 + d/3 + 2d²/9 + 14d³/81 + 35d⁴/243 + 91d⁵/729 + …),
//!
//! truncated after d⁵: relative error below 4·10⁻¹⁶ plus rounding (a few ulp in all).

/// Table cells per octave of the mantissa (7 bits).
const CELLS: usize = 128;

/// s^{−1/3} at the middle of each cell, s = (1 + (j + ½)/128)·2^r, row r = 0, 1, 2. Only a
/// starting point (the correction step absorbs its error), so bisection at compile time will do.
static INV_CBRT_TABLE: [f64; 3 * CELLS] = inv_cbrt_table();

const fn inv_cbrt_table() -> [f64; 3 * CELLS] {
    let mut t = [0.0; 3 * CELLS];
    let mut r = 0;
    while r < 3 {
        let mut j = 0;
        while j < CELLS {
            let s = (1.0 + (j as f64 + 0.5) / CELLS as f64) * (1u32 << r) as f64;
            // s ∈ [1, 8): s^{−1/3} ∈ (0.5, 1]
            let (mut lo, mut hi) = (0.5, 1.0);
            let mut k = 0;
            while k < 60 {
                let mid = 0.5 * (lo + hi);
                if s * mid * mid * mid > 1.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
                k += 1;
            }
            t[r * CELLS + j] = 0.5 * (lo + hi);
            j += 1;
        }
        r += 1;
    }
    t
}

/// a^{2/3} for a ≥ 0 (module doc); zero, subnormal, infinite and NaN inputs go to the library.
#[inline]
pub fn two_thirds_power(a: f64) -> f64 {
    const MANTISSA_BITS: u32 = 52;
    let bits = a.to_bits();
    let biased = (bits >> MANTISSA_BITS) as i64;
    if !(1..=2046).contains(&biased) {
        let c = a.cbrt();
        return c * c;
    }
    // e = biased − 1023 = 3q + r with 0 ≤ r < 3; the shift by 3·1023 keeps the division
    // on non-negative numbers.
    let shifted = biased + 2 * 1023;
    let q = shifted / 3 - 1023;
    let r = (shifted % 3) as usize;
    let cell = ((bits >> (MANTISSA_BITS - 7)) & (CELLS as u64 - 1)) as usize;
    let scale = f64::from_bits(((1023 - q) as u64) << MANTISSA_BITS);
    let y0 = INV_CBRT_TABLE[r * CELLS + cell] * scale;
    let ay0 = a * y0;
    let d = 1.0 - ay0 * (y0 * y0);
    let d2 = d * d;
    let low = 1.0 / 3.0 + d * (2.0 / 9.0);
    let high = 14.0 / 81.0 + d * (35.0 / 243.0) + d2 * (91.0 / 729.0);
    let series = 1.0 + d * low + (d2 * d) * high;
    ay0 * series
}

/// |x|^(num/den)·sign(x), with the exponents 1/2, 2/3 and 3/4 done by square roots and
/// [`two_thirds_power`]; (0, _) gives sign(x). sign(0) = sign(NaN) = 0. Branch-free in the sign,
/// which flips from sample to sample once the differentiator has converged.
#[inline(always)]
pub fn signed_power(x: f64, num: usize, den: usize) -> f64 {
    let a = x.abs();
    let m = match (num, den) {
        // |x|^0 = 1 but sign(0) = 0: a zero magnitude makes copysign give ±0
        (0, _) => {
            if a > 0.0 {
                1.0
            } else {
                0.0
            }
        }
        (1, 2) => a.sqrt(),
        (2, 3) => two_thirds_power(a),
        (3, 4) => {
            let s = a.sqrt();
            s * s.sqrt()
        }
        _ => a.powf(num as f64 / den as f64),
    };
    if x.is_nan() {
        0.0
    } else {
        m.copysign(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signed_power_matches_powf() {
        for &x in &[-3.7f64, -0.01, 0.0, 0.2, 5.0] {
            for &(n, d) in &[(1usize, 2usize), (2, 3), (3, 4), (4, 5)] {
                let want = x.abs().powf(n as f64 / d as f64) * f64::signum(x);
                let want = if x == 0.0 { 0.0 } else { want };
                assert!((signed_power(x, n, d) - want).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn sign_of_zero_and_nan_is_zero() {
        for &(n, d) in &[(0usize, 1usize), (1, 2), (2, 3), (3, 4), (4, 5)] {
            assert_eq!(signed_power(0.0, n, d), 0.0);
            assert_eq!(signed_power(-0.0, n, d), 0.0);
            assert_eq!(signed_power(f64::NAN, n, d), 0.0);
        }
        assert_eq!(signed_power(-2.5, 0, 1), -1.0);
        assert_eq!(signed_power(1e-300, 0, 1), 1.0);
    }

    #[test]
    fn two_thirds_power_is_within_a_few_ulp_over_the_whole_range() {
        // every table cell and exponent residue, from 1e-300 to 1e300, plus the edges
        let mut worst: f64 = 0.0;
        let mut a = 1.0e-300;
        while a < 1.0e300 {
            for k in 0..300 {
                let x = a * (1.0 + k as f64 / 300.0);
                let c = x.cbrt();
                let want = c * c;
                worst = worst.max(((two_thirds_power(x) - want) / want).abs());
            }
            a *= 7.3;
        }
        assert!(worst < 1.0e-15, "worst relative error {worst:e}");
        assert_eq!(two_thirds_power(0.0), 0.0);
        assert!((two_thirds_power(8.0) - 4.0).abs() <= 2.0 * 4.0 * f64::EPSILON);
        assert!((two_thirds_power(5e-320) / 5e-320f64.cbrt().powi(2) - 1.0).abs() < 1e-15);
        assert_eq!(two_thirds_power(f64::INFINITY), f64::INFINITY);
        assert!(two_thirds_power(f64::NAN).is_nan());
    }
}
