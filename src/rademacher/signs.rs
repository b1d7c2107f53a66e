//! # Rademacher sign vectors
//!
//! Either `S` independent draws of `k` fair signs (Monte Carlo, the paper's 1000), or all `2^k`
//! vectors (exact, for `k <= 16`). Draw `d` of the exhaustive set has `sigma_j = +1` exactly when
//! bit `j` of `d` is set.

use crate::error::{Error, Result};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Largest `k` for exhaustive enumeration (`2^16` vectors).
pub const MAX_EXACT_K: usize = 16;

/// How the expectation over signs is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SigmaMode {
    /// Mean over `draws` random sign vectors.
    MonteCarlo {
        /// Number of sign vectors `S`.
        draws: usize,
    },
    /// Every sign vector.
    Exact,
}

/// A set of sign vectors, stored draw-major: draw `d`'s signs are `values[d*k..(d+1)*k]`, which
/// is also the column-major layout of the `k x S` matrix `Sigma`.
#[derive(Debug, Clone)]
pub struct SignDraws {
    k: usize,
    draws: usize,
    values: Vec<f64>,
    exact: bool,
}

impl SignDraws {
    /// Draws for `mode`.
    pub fn new<R: Rng + ?Sized>(mode: SigmaMode, k: usize, rng: &mut R) -> Result<Self> {
        match mode {
            SigmaMode::MonteCarlo { draws } => Self::monte_carlo(k, draws, rng),
            SigmaMode::Exact => Self::exhaustive(k),
        }
    }

    /// `draws` random vectors of `k` signs, 64 signs per random word.
    pub fn monte_carlo<R: Rng + ?Sized>(k: usize, draws: usize, rng: &mut R) -> Result<Self> {
        if draws < 2 {
            return Err(Error::range(
                "sigma_draws",
                draws,
                "at least 2 (a standard error needs two draws)",
            ));
        }
        // Every caller's last line of defence: the draws are held as f64, 8 bytes a sign.
        let bytes = 8.0 * k as f64 * draws as f64;
        crate::limits::Limits::current().memory("the sign draws", "--sigma-draws", bytes)?;
        let mut values = Vec::with_capacity(k * draws);
        let mut bits = 0u64;
        let mut left = 0;
        for _ in 0..k * draws {
            if left == 0 {
                bits = rng.next_u64();
                left = 64;
            }
            values.push(if bits & 1 == 1 { 1.0 } else { -1.0 });
            bits >>= 1;
            left -= 1;
        }
        Ok(Self {
            k,
            draws,
            values,
            exact: false,
        })
    }

    /// One vector of `k` plus signs: the supremum over trees then is the largest sample mean,
    /// `max_pi (1/k) sum_j f_pi(x_j)` (the empirical optimum of the planner-error check).
    pub fn ones(k: usize) -> Self {
        Self {
            k,
            draws: 1,
            values: vec![1.0; k],
            exact: false,
        }
    }

    /// All `2^k` sign vectors.
    pub fn exhaustive(k: usize) -> Result<Self> {
        if k > MAX_EXACT_K {
            return Err(Error::range(
                "samples with sigma exact",
                k,
                format!("1..={MAX_EXACT_K} (2^k sign vectors); use Monte Carlo signs (sigma mc) for larger k"),
            ));
        }
        let draws = 1usize << k;
        let mut values = Vec::with_capacity(k * draws);
        for d in 0..draws {
            for j in 0..k {
                values.push(if (d >> j) & 1 == 1 { 1.0 } else { -1.0 });
            }
        }
        Ok(Self {
            k,
            draws,
            values,
            exact: true,
        })
    }

    /// Signs per vector.
    pub fn k(&self) -> usize {
        self.k
    }

    /// Number of vectors.
    pub fn draws(&self) -> usize {
        self.draws
    }

    /// True for the exhaustive set.
    pub fn is_exact(&self) -> bool {
        self.exact
    }

    /// Draw `d`'s signs.
    pub fn draw(&self, d: usize) -> &[f64] {
        &self.values[d * self.k..(d + 1) * self.k]
    }

    /// All signs, draw-major (`Sigma` as a column-major `k x S` matrix).
    pub fn draw_major(&self) -> &[f64] {
        &self.values
    }

    /// All signs, sample-major: sample `j`'s signs over the draws at `[j*S..(j+1)*S]`, each
    /// multiplied by `scale`.
    pub fn sample_major(&self, scale: f64) -> Vec<f64> {
        let mut out = vec![0.0; self.values.len()];
        for d in 0..self.draws {
            for j in 0..self.k {
                out[j * self.draws + d] = scale * self.values[d * self.k + j];
            }
        }
        out
    }

    /// The constant `(1/k) sum_j sigma_j r_j` for each draw.
    pub fn weighted_sums(&self, r: &[f64]) -> Vec<f64> {
        let inv = 1.0 / self.k as f64;
        (0..self.draws)
            .map(|d| self.draw(d).iter().zip(r).map(|(s, r)| s * r).sum::<f64>() * inv)
            .collect()
    }

    /// Mean of per-draw values, with its Monte Carlo standard error (zero for the exact set).
    pub fn mean_se(&self, per_draw: &[f64]) -> MeanSe {
        let n = per_draw.len() as f64;
        let mean = per_draw.iter().sum::<f64>() / n;
        let se = if self.exact || per_draw.len() < 2 {
            0.0
        } else {
            let var = per_draw.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            (var / n).sqrt()
        };
        MeanSe { mean, std_err: se }
    }
}

/// A mean and its standard error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanSe {
    /// The mean.
    pub mean: f64,
    /// Its standard error.
    pub std_err: f64,
}
