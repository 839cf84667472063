//! e^x as an inlinable function, so that the several exponentials of one controller or plant
//! step (the compensator's Gaussians, the friction's tanh) run side by side instead of one
//! library call after another.
//!
//! x = (256·m + j)·ln2/256 + r with k = 256·m + j = round(256·x/ln2), 0 ≤ j < 256,
//! |r| ≤ ln2/512; e^x = 2^m · 2^{j/256} · e^r, with 2^{j/256} from a table (2 KiB) and e^r
//! from its Taylor polynomial of degree 4 (truncation below r⁵/120 < 4·10⁻¹⁷), summed as
//! (1 + r) + r²·(1/2 + r/6) + r⁴/24 so that its terms form side by side (the exponential is on
//! the longest chain of a plant sub-step, through the friction's tanh). ln2/256 is split
//! Cody–Waite style into a high part with 21 trailing zero bits (k·hi exact for |k| < 2²¹)
//! and a low part. The relative error is a few units in the last place; outside |x| < 708
//! (overflow, subnormal results) and for NaN it defers to the library.

use super::ROUND_TO_INTEGER as ROUNDING;
use std::f64::consts::LN_2;

/// Table cells per octave.
const CELLS: usize = 256;

/// 2^{j/256}, j = 0 … 255.
static TWO_POW_CELL: [f64; CELLS] = two_pow_table();

/// 2^{j/256} = e^{j·ln2/256}, the Taylor series summed smallest term first.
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

/// 256/ln2.
const CELLS_PER_LN2: f64 = CELLS as f64 / LN_2;
/// High part of ln2/256 (ln2's leading 32 bits, exact in f64, over 256).
const LN2_HI_CELL: f64 = 6.931_471_803_691_238e-1 / CELLS as f64;
/// ln2/256 − LN2_HI_CELL.
const LN2_LO_CELL: f64 = 1.908_214_929_270_587_7e-10 / CELLS as f64;

/// Bit pattern of [`ROUNDING`]: subtracted from the bits of x·256/ln2 + ROUNDING, it leaves k.
const ROUNDING_BITS: i64 = ROUNDING.to_bits() as i64;
/// log2 of [`CELLS`]: 2^m·2^{j/CELLS} has its exponent field at bit 52, k = CELLS·m + j.
const CELL_BITS: u32 = CELLS.trailing_zeros();

/// e^x (module doc).
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    if !in_range(x) {
        return x.exp();
    }
    exp_in_range(x)
}

/// e^x for each lane, the same numbers as [`exp`] of each: the lanes' arithmetic is written
/// side by side, all in floating-point and 64-bit integer operations, so the compiler can take
/// two lanes at once in one vector register (the compensator's Gaussians need four).
#[inline(always)]
pub fn exp_lanes<const N: usize>(x: [f64; N]) -> [f64; N] {
    let mut out = [0.0; N];
    if !x.iter().all(|&v| in_range(v)) {
        for (o, &v) in out.iter_mut().zip(&x) {
            *o = exp(v);
        }
        return out;
    }
    // (a loop rather than `map`, which the compiler would not always inline)
    for (o, &v) in out.iter_mut().zip(&x) {
        *o = exp_in_range(v);
    }
    out
}

/// Whether x lies where [`exp_in_range`] holds, |x| < 708 (false for NaN).
#[inline(always)]
fn in_range(x: f64) -> bool {
    x.abs() < 708.0
}

/// e^x for |x| < 708 (module doc).
#[inline(always)]
fn exp_in_range(x: f64) -> f64 {
    let shifted = x * CELLS_PER_LN2 + ROUNDING;
    let k = shifted.to_bits() as i64 - ROUNDING_BITS;
    let kf = shifted - ROUNDING;
    let r = (x - kf * LN2_HI_CELL) - kf * LN2_LO_CELL;
    let r2 = r * r;
    let er = (1.0 + r) + (r2 * (0.5 + r * (1.0 / 6.0)) + (r2 * r2) * (1.0 / 24.0));
    let j = k & (CELLS as i64 - 1);
    // 2^m with m = (k − j)/CELLS: (k − j)·2^{52 − CELL_BITS} = m·2^52, plus the bias
    let scale = f64::from_bits((((k - j) << (52 - CELL_BITS)) + (1023 << 52)) as u64);
    // 2^{j/CELLS}·2^m is exact (a power of two scales it), and forms while e^r does
    (TWO_POW_CELL[j as usize] * scale) * er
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
    fn lanes_give_the_numbers_of_one_lane() {
        let mut x = -707.5;
        while x < 707.5 {
            let lanes = [x, -0.5 * x, x * 1e-3, 0.25 - x * 1e-6];
            assert_eq!(exp_lanes(lanes), lanes.map(exp), "at {x}");
            x += 0.731;
        }
        let edges = [0.0, -1000.0, f64::NAN, 3.0];
        let got = exp_lanes(edges);
        assert_eq!((got[0], got[1], got[3]), (1.0, 0.0, exp(3.0)));
        assert!(got[2].is_nan());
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
