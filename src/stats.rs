//! # Sample statistics

/// The mean of `xs` and its standard error (the sample sd over sqrt(n); 0 for one value).
pub fn mean_se(xs: impl Iterator<Item = f64>) -> (f64, f64) {
    let v: Vec<f64> = xs.collect();
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let se = if v.len() > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt()
    } else {
        0.0
    };
    (mean, se)
}

/// The Clopper-Pearson (exact binomial) confidence interval of level `level` (for example
/// 0.95) for a proportion after `k` successes in `n` trials. `(0, 1)` when `n = 0`.
pub fn clopper_pearson(k: usize, n: usize, level: f64) -> (f64, f64) {
    use statrs::distribution::{Beta, ContinuousCDF};
    if n == 0 {
        return (0.0, 1.0);
    }
    let alpha = 1.0 - level;
    let (k, nf) = (k.min(n) as f64, n as f64);
    // Beta shapes are positive here, so construction cannot fail.
    let quantile = |a: f64, b: f64, p: f64| {
        Beta::new(a, b)
            .map(|d| d.inverse_cdf(p))
            .unwrap_or(f64::NAN)
    };
    let lo = if k == 0.0 {
        0.0
    } else {
        quantile(k, nf - k + 1.0, alpha / 2.0)
    };
    let hi = if k == nf {
        1.0
    } else {
        quantile(k + 1.0, nf - k, 1.0 - alpha / 2.0)
    };
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values: 0 of 200 gives (0, 1 - 0.025^(1/200)) = (0, 0.018277); 10 of 200
    /// gives about (0.0243, 0.0901) (the exact interval, as R's binom.test prints it).
    #[test]
    fn clopper_pearson_reference_values() {
        let (lo, hi) = clopper_pearson(0, 200, 0.95);
        assert_eq!(lo, 0.0);
        assert!(
            (hi - (1.0 - 0.025f64.powf(1.0 / 200.0))).abs() < 1e-9,
            "{hi}"
        );
        let (lo, hi) = clopper_pearson(10, 200, 0.95);
        assert!(
            (lo - 0.02424).abs() < 2e-4 && (hi - 0.09009).abs() < 2e-4,
            "{lo} {hi}"
        );
        let (lo, hi) = clopper_pearson(200, 200, 0.95);
        assert!((lo - 0.025f64.powf(1.0 / 200.0)).abs() < 1e-9 && hi == 1.0);
    }
}

/// `N(0, sd^2)` truncated to `[-bound, bound]` (no noise when `sd` or `bound` is 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruncatedNormal {
    /// Standard deviation before truncation.
    pub sd: f64,
    /// Truncation `|x| <= bound`.
    pub bound: f64,
}

impl TruncatedNormal {
    /// `sd^2 (1 - 2 beta phi(beta) / (2 Phi(beta) - 1))` with `beta = bound / sd`.
    pub fn variance(&self) -> f64 {
        use statrs::distribution::{Continuous, ContinuousCDF, Normal};
        let a = self.bound;
        if a == 0.0 || self.sd == 0.0 {
            return 0.0;
        }
        let std = Normal::standard();
        let beta = a / self.sd;
        let mass = 2.0 * std.cdf(beta) - 1.0;
        self.sd * self.sd * (1.0 - 2.0 * beta * std.pdf(beta) / mass)
    }

    /// One draw by inverse-CDF sampling: exact, one uniform per call (none without noise).
    pub fn sample<R: rand::Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        use rand::RngExt;
        use statrs::distribution::{ContinuousCDF, Normal};
        let a = self.bound;
        if a == 0.0 || self.sd == 0.0 {
            return 0.0;
        }
        let std = Normal::standard();
        let hi = std.cdf(a / self.sd);
        let lo = 1.0 - hi;
        let u = lo + (hi - lo) * rng.random::<f64>();
        (self.sd * std.inverse_cdf(u.clamp(lo, hi))).clamp(-a, a)
    }
}

/// The `p`-quantile (0..=1) of `xs` by the nearest-rank method.
pub fn quantile(xs: &[f64], p: f64) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}
