//! # Vector kernels over sign draws
//!
//! The exact induction spends its time in a few loops over length-`S` vectors (one entry per
//! sign draw). These run through `pulp`'s runtime dispatch, which compiles each loop for the
//! widest instruction set the machine has (AVX-512, AVX2, or the baseline). Rust never fuses
//! `a * x + y` into an FMA on its own, so every path rounds identically and results do not
//! depend on the machine's vector width.

use pulp::Arch;

/// Runtime-dispatched kernels; cheap to copy.
#[derive(Debug, Clone, Copy)]
pub struct Kernels {
    arch: Arch,
}

impl Default for Kernels {
    fn default() -> Self {
        Self { arch: Arch::new() }
    }
}

impl Kernels {
    /// `y += a * x`.
    #[inline]
    pub fn axpy(&self, y: &mut [f64], a: f64, x: &[f64]) {
        self.arch.dispatch(
            #[inline(always)]
            || {
                for (yi, xi) in y.iter_mut().zip(x) {
                    *yi += a * xi;
                }
            },
        )
    }

    /// `y = max(y, x)` elementwise, for finite values.
    #[inline]
    pub fn max_assign(&self, y: &mut [f64], x: &[f64]) {
        self.arch.dispatch(
            #[inline(always)]
            || {
                for (yi, &xi) in y.iter_mut().zip(x) {
                    *yi = if xi > *yi { xi } else { *yi };
                }
            },
        )
    }

    /// `y = max(y * hi, y * lo)` elementwise: a known state's best subtree for either sign.
    #[inline]
    pub fn signed_envelope(&self, y: &mut [f64], hi: f64, lo: f64) {
        self.arch.dispatch(
            #[inline(always)]
            || {
                for yi in y.iter_mut() {
                    let (a, b) = (*yi * hi, *yi * lo);
                    *yi = if a > b { a } else { b };
                }
            },
        )
    }
}

/// The position of the `k`-th set bit of `x` (from 0, lowest first; `k < x.count_ones()`),
/// by halving on popcounts: five steps without data-dependent branches, where clearing the
/// lowest bit `k` times mispredicts its loop exit on most legal rollout steps.
pub fn nth_set_bit(mut x: u32, mut k: u32) -> u32 {
    debug_assert!(k < x.count_ones());
    let mut pos = 0;
    for width in [16u32, 8, 4, 2, 1] {
        let low = (x & ((1u32 << width) - 1)).count_ones();
        let up = u32::from(k >= low);
        k -= low * up;
        x >>= width * up;
        pos += width * up;
    }
    pos
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_match_scalar_loops() {
        let k = Kernels::default();
        let x: Vec<f64> = (0..1003).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut y: Vec<f64> = (0..1003).map(|i| (i as f64 * 0.11).cos()).collect();
        let mut y2 = y.clone();
        k.axpy(&mut y, 0.3, &x);
        for (a, b) in y2.iter_mut().zip(&x) {
            *a += 0.3 * b;
        }
        assert_eq!(y, y2);
        k.max_assign(&mut y, &x);
        for (a, &b) in y2.iter_mut().zip(&x) {
            *a = a.max(b);
        }
        assert_eq!(y, y2);
        k.signed_envelope(&mut y, 2.0, -1.0);
        for a in y2.iter_mut() {
            *a = (*a * 2.0).max(*a * -1.0);
        }
        assert_eq!(y, y2);
    }

    #[test]
    fn nth_set_bit_matches_clearing_the_lowest_bits() {
        let high = [u32::MAX, 0x8000_0001, 0xF0F0_F0F0, 0x1234_5678, 1 << 31];
        for x in (1..1u32 << 16).chain(high) {
            for k in 0..x.count_ones() {
                assert_eq!(nth_set_bit(x, k), by_clearing(x, k), "x = {x:#x}, k = {k}");
            }
        }
    }

    /// The oracle: clear the lowest set bit `k` times, then read the lowest.
    fn by_clearing(mut x: u32, k: u32) -> u32 {
        for _ in 0..k {
            x &= x - 1;
        }
        x.trailing_zeros()
    }
}
