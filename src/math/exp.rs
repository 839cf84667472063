//! e^x as an inlinable function, so that the several exponentials of one controller or plant
//! step (the compensator's Gaussians, the friction's tanh) run side by side instead of one
//! library call after another.
//!
//! x = (64·m + j)·ln2/64 + r with k = 64·m + j = round(64·x/ln2), 0 ≤ j < 64, |r| ≤ ln2/128;
//! e^x = 2^m · 2^{j/64} · e^r, with 2^{j/64} from a table and e^r from its Taylor polynomial of
//! degree 5 (truncation below r⁶/720 < 4·10⁻¹⁷). ln2/64 is split Cody–Waite style into a high
//! part with 21 trailing zero bits (k·hi exact for |k| < 2²¹) and a low part. The relative
//! error is a few units in the last place; outside |x| < 708 (overflow, subnormal results) and
//! for NaN it defers to the library.

use std::f64::consts::LN_2;

/// Table cells per octave.
const CELLS: usize = 64;

/// 2^{j/64}, j = 0 … 63.
static TWO_POW_J64: [f64; CELLS] = two_pow_table();

/// 2^{j/64} = e^{j·ln2/64}, the Taylor series summed smallest term first.
const fn two_pow_table() -> [f64; CELLS] {
    let mut t = [0.0; CELLS];
    let mut j = 0;
    while j < CELLS {
        let y = j as f64 * LN_2 / CELLS as f64;
        let mut terms = [0.0; 30];
        terms[0] = 1.0;
        let mut k = 1;
        while k < 30 {
            terms[k] = terms[k - 1] * y / k as f64;
            k += 1;
        }
        let mut sum = 0.0;
        let mut k = 30;
        while k > 0 {
            k -= 1;
            sum += terms[k];
        }
        t[j] = sum;
        j += 1;
    }
    t
}

/// 64/ln2.
const CELLS_PER_LN2: f64 = CELLS as f64 / LN_2;
/// High part of ln2/64 (ln2's leading 32 bits, exact in f64, over 64).
const LN2_HI_CELL: f64 = 6.931_471_803_691_238e-1 / CELLS as f64;
/// ln2/64 − LN2_HI_CELL.
const LN2_LO_CELL: f64 = 1.908_214_929_270_587_7e-10 / CELLS as f64;
/// 1.5·2⁵²: adding it rounds to an integer held in the low mantissa bits.
const ROUNDING: f64 = 6_755_399_441_055_744.0;

/// e^x (module doc).
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    if x.is_nan() || x.abs() >= 708.0 {
        return x.exp();
    }
    let shifted = x * CELLS_PER_LN2 + ROUNDING;
    let k = shifted.to_bits() as i64 as i32;
    let kf = shifted - ROUNDING;
    let r = (x - kf * LN2_HI_CELL) - kf * LN2_LO_CELL;
    let r2 = r * r;
    let tail = 0.5 + r * (1.0 / 6.0) + r2 * (1.0 / 24.0 + r * (1.0 / 120.0));
    let er = 1.0 + (r + r2 * tail);
    let j = (k & (CELLS as i32 - 1)) as usize;
    let m = k >> 6;
    let scale = f64::from_bits(((m + 1023) as u64) << 52);
    TWO_POW_J64[j] * er * scale
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_library_to_a_few_ulp() {
        let mut worst: f64 = 0.0;
        let mut x = -707.9;
        while x < 707.9 {
            let (got, want) = (exp(x), x.exp());
            worst = worst.max(((got - want) / want).abs());
            x += 0.012_345_6;
        }
        for k in -2000..2000 {
            let x = k as f64 * 1e-4;
            let (got, want) = (exp(x), x.exp());
            worst = worst.max(((got - want) / want).abs());
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst relative error {worst:e}");
    }

    #[test]
    fn edges_defer_to_the_library() {
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-1000.0), 0.0);
        assert_eq!(exp(1000.0), f64::INFINITY);
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(-740.0), (-740.0f64).exp());
    }
}
