//! # Theorem 1 as a calculator, and its validation
//!
//! Every bound here has the form `bound(n) = c + a sqrt(L / (2n))`: a complexity term `c`, a
//! range term with scale `a` and log term `L`. [`BoundForm`] evaluates and inverts it.
//!
//! ## Eq. (7), verbatim ([`paper`])
//!
//! `2 R_hat_max + 3 R_max / (1 - gamma) sqrt( ln(4 |A| K / delta) / (2n) )`, with
//! `K = sum_i |S_i|`. [`paper_finite`] replaces `R_max / (1 - gamma)` by the range of a
//! horizon-`H` return, `R_max (1 - gamma^(H+1)) / (1 - gamma)`.
//!
//! ## The per-factor form ([`per_factor`]): the paper's argument, not valid for M_C
//!
//! The proof writes `Q_pi - Q_hat_pi = sum_i (Q_i,pi - Q_hat_i,pi)`. For one factor `i` and
//! action `a`, the two-sided uniform deviation bound with the empirical Rademacher complexity
//! (Bartlett and Mendelson 2002; Mohri et al. 2018, Thm 3.3, both tails) gives, with
//! probability at least `1 - delta'`,
//!
//! `sup_pi |Q_i,pi(b_i, a) - Q_hat_i,pi(b_i, a)| <= 2 R_hat_{i,a} + 3 B_i sqrt( ln(4/delta') / (2n) )`,
//!
//! where `B_i` is the range of factor `i`'s `f_pi`. A union bound over the `|C| |A|` pairs
//! `(i, a)` with `delta' = delta / (|C| |A|)` makes all of them hold at once with probability at
//! least `1 - delta`, and then, for every `a` and every tree, the triangle inequality gives
//!
//! `|Q_pi(b, a) - Q_hat_pi(b, a)| <= sum_i [ 2 R_hat_{i,a} + 3 B_i sqrt( ln(4 |C| |A| / delta) / (2n) ) ]`.
//!
//! We report the maximum over `a` of this sum. One gap remains, shared with the paper's proof: a
//! joint policy tree acts on every factor's readings, so the functions it induces on factor `i`
//! form a richer class than factor `i`'s own trees, and `R_hat_{i,a}` measured on the latter
//! does not cover it. [`validate`](crate::experiment::validate) measures the joint deviation over the product model and
//! finds it above the sum of per-factor suprema from n = 100 on for |C| = 2 and 3 and from
//! n = 300 for |C| = 4 (at n = 10 it is below), so this form is **not** a proof for `M_C`'s
//! class; every table and figure labels it so.
//!
//! ## Valid for M_C's own class ([`joint`])
//!
//! Three forms that apply a uniform deviation bound to the trees of `M_C` itself, with the
//! same-sample `R_hat`: Mohri's two-sided bound with the worst-case range and with the class's
//! exact range, and a variance-sensitive form (Bousquet's inequality with a self-bounding
//! `R_hat`). Their derivations are in [`joint`].
//!
//! Eq. (7) instead keeps a single factor's term (the
//! maximum) where the argument yields a sum of `|C|` of them, and unions over `|A| K` events
//! where `|C| |A|` suffice; so for `|C| > 1` it can be smaller than what its own proof supports.
//!
//! `B_i` is the factor's realised reward range times `(1 - gamma^(H+1)) / (1 - gamma)` for a
//! horizon-`H` tree (or `1 / (1 - gamma)` without a horizon): `f_pi` sums `H + 1` discounted
//! rewards, each within the range.
//!
//! ## Validation ([`validate`](crate::experiment::validate))
//!
//! The exact uniform deviation `sup_pi |Q_pi - Q_hat_pi|` over all trees, by the signed backward
//! induction of [`crate::policy_tree::induction`], against each bound, over many trials.
//!
//! ## References
//! - Bartlett, Mendelson (2002), *Rademacher and Gaussian complexities*, JMLR 3.
//! - Mohri, Rostamizadeh, Talwalkar (2018), *Foundations of Machine Learning*, 2nd ed., Thm 3.3.
//! - The seed paper, Theorem 1 and Appendix A; spec 03.

pub mod deviation;
pub mod joint;

use crate::error::{check_half_open, Error, Result};
use serde::{Deserialize, Serialize};

/// `bound(n) = complexity + scale * sqrt(log_term / (2n))`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundForm {
    /// The complexity term `c` (twice the Rademacher complexity, or a sum of such).
    pub complexity: f64,
    /// The scale `a` of the range term (3 times a range).
    pub scale: f64,
    /// The log term `L` (for example `ln(4 |A| K / delta)`).
    pub log_term: f64,
}

/// A bound evaluated at one `n`, with both terms apart.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoundTerms {
    /// The complexity term.
    pub complexity: f64,
    /// The range (concentration) term.
    pub range: f64,
    /// Their sum.
    pub total: f64,
}

impl BoundForm {
    /// The range term at `n` samples.
    pub fn range_term(&self, n: f64) -> f64 {
        self.scale * (self.log_term / (2.0 * n)).sqrt()
    }

    /// Both terms and the total at `n >= 1` samples.
    pub fn at(&self, n: u64) -> Result<BoundTerms> {
        check_n(n)?;
        let range = self.range_term(n as f64);
        Ok(BoundTerms {
            complexity: self.complexity,
            range,
            total: self.complexity + range,
        })
    }

    /// The smallest `n` with `bound(n) <= eps`, or `None` when no `n` reaches it (the
    /// complexity term alone is at least `eps`). It satisfies `bound(n) <= eps < bound(n - 1)`.
    pub fn smallest_n(&self, eps: f64) -> Result<Option<u64>> {
        if !(eps.is_finite() && eps > 0.0) {
            return Err(Error::range("target_error", eps, "a finite number > 0"));
        }
        let gap = eps - self.complexity;
        if gap <= 0.0 {
            return Ok(None);
        }
        if self.scale == 0.0 || self.log_term <= 0.0 {
            return Ok(Some(1));
        }
        let real = self.scale * self.scale * self.log_term / (2.0 * gap * gap);
        if real >= 9.0e15 {
            return Err(Error::TooLarge {
                what: format!("reaching a bound of {eps}"),
                needed: format!("{real:.3e}"),
                unit: "samples".into(),
                cap: "9e15 (exact integers in f64)".into(),
                hint: "raise --target-error".into(),
            });
        }
        let bound = |n: u64| self.complexity + self.range_term(n as f64);
        let mut n = (real.ceil() as u64).max(1);
        // The closed form can be off by one in floating point; settle it on the definition.
        while bound(n) > eps {
            n += 1;
        }
        while n > 1 && bound(n - 1) <= eps {
            n -= 1;
        }
        Ok(Some(n))
    }
}

fn check_n(n: u64) -> Result<()> {
    if n == 0 {
        return Err(Error::range("n", n, "a whole number >= 1 (samples)"));
    }
    Ok(())
}

pub(crate) fn check_delta(delta: f64) -> Result<()> {
    if delta.is_finite() && delta > 0.0 && delta < 1.0 {
        Ok(())
    } else {
        Err(Error::range("delta", delta, "(0, 1)"))
    }
}

fn check_nonneg(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(Error::range(name, v, "a finite number >= 0"))
    }
}

/// `(1 - gamma^(H+1)) / (1 - gamma)` for a horizon (`H + 1` at `gamma = 1`), `1 / (1 - gamma)`
/// without one.
pub fn horizon_factor(gamma: f64, horizon: Option<usize>) -> Result<f64> {
    if let (1.0, Some(h)) = (gamma, horizon) {
        return Ok(h as f64 + 1.0);
    }
    check_half_open("gamma", gamma, 0.0, 1.0)?;
    Ok(match horizon {
        // `h as i32` wrapped for h >= 2^31 (4294967297 became 1, so the range read 3.556
        // instead of 18.7). powi where the exponent fits (the committed records' arithmetic),
        // else powf: gamma^h has underflowed to 0 long before, the limit the sum tends to.
        Some(h) => {
            let tail = match i32::try_from(h).ok().and_then(|h| h.checked_add(1)) {
                Some(e) => gamma.powi(e),
                None => gamma.powf(h as f64 + 1.0),
            };
            (1.0 - tail) / (1.0 - gamma)
        }
        None => 1.0 / (1.0 - gamma),
    })
}

/// The inputs of Eq. (7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperInputs {
    /// `R_hat_max`, the max over factors and actions.
    pub r_hat_max: f64,
    /// `R_max`, the reward range.
    pub r_max: f64,
    /// Discount.
    pub gamma: f64,
    /// `|A|`.
    pub actions: usize,
    /// `K = sum_i |S_i|`.
    pub k_states: f64,
    /// Failure probability.
    pub delta: f64,
}

impl PaperInputs {
    fn validate(&self) -> Result<()> {
        check_nonneg("r_hat", self.r_hat_max)?;
        check_nonneg("r_max", self.r_max)?;
        check_half_open("gamma", self.gamma, 0.0, 1.0)?;
        check_delta(self.delta)?;
        if self.actions == 0 {
            return Err(Error::range("actions", 0, "a whole number >= 1"));
        }
        if !(self.k_states.is_finite() && self.k_states >= 1.0) {
            return Err(Error::range("k_states", self.k_states, "a number >= 1"));
        }
        Ok(())
    }

    fn log_term(&self) -> f64 {
        (4.0 * self.actions as f64 * self.k_states / self.delta).ln()
    }
}

/// Eq. (7) verbatim: `2 R_hat + 3 R_max / (1 - gamma) sqrt(ln(4|A|K/delta) / (2n))`.
pub fn paper(inp: &PaperInputs) -> Result<BoundForm> {
    inp.validate()?;
    Ok(BoundForm {
        complexity: 2.0 * inp.r_hat_max,
        scale: 3.0 * inp.r_max * horizon_factor(inp.gamma, None)?,
        log_term: inp.log_term(),
    })
}

/// Eq. (7) with the range of a horizon-`H` return in place of `R_max / (1 - gamma)`.
pub fn paper_finite(inp: &PaperInputs, horizon: usize) -> Result<BoundForm> {
    inp.validate()?;
    Ok(BoundForm {
        complexity: 2.0 * inp.r_hat_max,
        scale: 3.0 * inp.r_max * horizon_factor(inp.gamma, Some(horizon))?,
        log_term: inp.log_term(),
    })
}

/// The inputs of the per-factor form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PerFactorInputs {
    /// `max_a sum_i R_hat_{i,a}`.
    pub r_hat_sum: f64,
    /// Each factor's realised reward range.
    pub factor_ranges: Vec<f64>,
    /// Discount.
    pub gamma: f64,
    /// `|A|`.
    pub actions: usize,
    /// Failure probability.
    pub delta: f64,
    /// The horizon of the trees, if finite.
    pub horizon: Option<usize>,
}

/// `max_a sum_i [2 R_hat_{i,a}] + sum_i 3 B_i sqrt(ln(4 |C| |A| / delta) / (2n))`.
pub fn per_factor(inp: &PerFactorInputs) -> Result<BoundForm> {
    check_nonneg("r_hat", inp.r_hat_sum)?;
    check_delta(inp.delta)?;
    if inp.actions == 0 {
        return Err(Error::range("actions", 0, "a whole number >= 1"));
    }
    if inp.factor_ranges.is_empty() {
        return Err(Error::invalid("per-factor bound", "no factor ranges given"));
    }
    for &b in &inp.factor_ranges {
        check_nonneg("factor reward range", b)?;
    }
    let h = horizon_factor(inp.gamma, inp.horizon)?;
    let c = inp.factor_ranges.len() as f64;
    Ok(BoundForm {
        complexity: 2.0 * inp.r_hat_sum,
        scale: 3.0 * h * inp.factor_ranges.iter().sum::<f64>(),
        log_term: (4.0 * c * inp.actions as f64 / inp.delta).ln(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn inputs() -> PaperInputs {
        PaperInputs {
            r_hat_max: 0.5,
            r_max: 2.0,
            gamma: 0.5,
            actions: 3,
            k_states: 10.0,
            delta: 0.1,
        }
    }

    /// By hand: 2*0.5 = 1; 3*2/(1-0.5) = 12; ln(4*3*10/0.1) = ln 1200 = 7.0900768;
    /// sqrt(7.0900768/200) = 0.18828272; 12*0.18828272 = 2.2593927.
    #[test]
    fn paper_bound_by_hand() {
        let t = paper(&inputs()).unwrap().at(100).unwrap();
        assert_relative_eq!(t.complexity, 1.0);
        assert_relative_eq!(t.range, 2.2593927, epsilon = 1e-6);
        assert_relative_eq!(t.total, 3.2593927, epsilon = 1e-6);
        // Finite horizon H = 1: (1 - 0.25)/(0.5) = 1.5, so 3*2*1.5 = 9 and 9*0.188283.
        let f = paper_finite(&inputs(), 1).unwrap().at(100).unwrap();
        assert_relative_eq!(f.range, 9.0 * 0.18828272, epsilon = 1e-6);
    }

    /// By hand: complexity 2*0.7 = 1.4; ranges 1 + 3 = 4, horizon 0 gives factor 1, so scale 12;
    /// ln(4*2*3/0.05) = ln 480 = 6.173786; sqrt(6.173786/20) = 0.555598; 12*0.555598 = 6.667176.
    #[test]
    fn per_factor_bound_by_hand() {
        let f = per_factor(&PerFactorInputs {
            r_hat_sum: 0.7,
            factor_ranges: vec![1.0, 3.0],
            gamma: 0.9,
            actions: 3,
            delta: 0.05,
            horizon: Some(0),
        })
        .unwrap();
        let t = f.at(10).unwrap();
        assert_relative_eq!(t.complexity, 1.4);
        assert_relative_eq!(t.range, 6.667176, epsilon = 1e-5);
    }

    #[test]
    fn monotone_in_every_input() {
        let base = inputs();
        let b = |i: &PaperInputs, n: u64| paper(i).unwrap().at(n).unwrap().total;
        for n in [1, 2, 10, 100, 1000] {
            assert!(b(&base, n + 1) < b(&base, n), "not decreasing in n");
            let mut d = base;
            d.delta = 0.2;
            assert!(b(&d, n) < b(&base, n), "not decreasing in delta");
            let mut k = base;
            k.k_states = 20.0;
            assert!(b(&k, n) > b(&base, n), "not increasing in K");
            let mut r = base;
            r.r_hat_max = 0.6;
            assert!(b(&r, n) > b(&base, n), "not increasing in R_hat");
        }
    }

    #[test]
    fn inversion_gives_the_smallest_n() {
        let f = paper(&inputs()).unwrap();
        for eps in [1.5, 2.0, 3.26, 5.0, 100.0] {
            let n = f.smallest_n(eps).unwrap().unwrap();
            assert!(f.at(n).unwrap().total <= eps);
            if n > 1 {
                assert!(
                    f.at(n - 1).unwrap().total > eps,
                    "eps {eps}: n - 1 = {} also works",
                    n - 1
                );
            }
        }
        assert_eq!(
            f.smallest_n(1.0).unwrap(),
            None,
            "eps equal to the complexity term"
        );
        assert_eq!(f.smallest_n(0.5).unwrap(), None);
    }

    #[test]
    fn bad_inputs_are_rejected() {
        let mut i = inputs();
        assert!(paper(&i).unwrap().at(0).is_err());
        i.delta = 1.0;
        assert!(paper(&i).is_err());
        i = inputs();
        i.gamma = 1.0;
        assert!(paper(&i).is_err());
        i = inputs();
        i.r_hat_max = -0.1;
        assert!(paper(&i).is_err());
        i = inputs();
        i.r_max = -1.0;
        assert!(paper(&i).is_err());
    }
}
