//! # Theorem 1 for M_C's own policy class
//!
//! Theorem 1's left side is `max_a sup_pi |Q_pi(b, a) - Q_hat_pi(b, a)|`, where `pi` ranges over
//! the policy trees of `M_C` itself: the product model ([`crate::model::object::ProductModel`]),
//! one action for all factors, chosen from all their readings. The per-factor argument of the
//! paper bounds a smaller class (each factor's own trees) and is not a proof for this one; the
//! validation measures the gap. The forms here apply a uniform-deviation bound **directly** to
//! the class `F_a = { f_pi : pi a tree of M_C with root action a }` and are valid for it.
//!
//! ## Setting and assumptions
//! - (A1) The `n` samples `x_j = (c_j, r_j, o_j, c'_j)` of root action `a` are i.i.d.: `c ~ b`,
//!   then one step of `M_C`. `f_pi(x) = r + gamma V_pi(o; c')`, `Q_pi(b, a) = E f_pi(x)` and
//!   `Q_hat_pi(b, a) = (1/n) sum_j f_pi(x_j)`.
//! - (A2) `F_a` is finite (trees of horizon `H` over finite observation spaces), so no
//!   measurability question arises.
//! - (A3) Every `f_pi(x)` on the support lies in an interval `[lo, hi]` of length `B`:
//!   - worst case ([`JointForm::WorstRange`]): `B_C = (r_hi - r_lo) (1 - gamma^(H+1)) / (1 - gamma)`
//!     from `M_C`'s one-step reward range `[r_lo, r_hi]`;
//!   - the class's own range ([`JointForm::ClassRange`], [`JointForm::Bernstein`]): `lo = min`,
//!     `hi = max` of `f_pi(x)` over every tree and every `x` in the support, computed exactly
//!     by [`class_envelope`] (below).
//! - (A4) For the variance-sensitive form, `sigma^2 >= sup_pi Var f_pi(x)` (the envelope below).
//!
//! `R_hat = E_sigma sup_pi (1/n) sum_j sigma_j f_pi(x_j)` is the empirical Rademacher complexity
//! on the **same** `n` samples, and `R_n = E R_hat`. Adding a constant `kappa` to every `f` does
//! not change `R_hat` (the constant's term has mean zero), so we work with `g = f - kappa`,
//! `kappa = (lo + hi) / 2`, `|g| <= B / 2`.
//!
//! ## Four events per root action, each of probability at most `e^-t`
//! With `t = ln(4 |A| / delta)`, a union over these `4 |A|` events holds all of them at once with
//! probability at least `1 - delta`.
//! 1. and 2. **The two tails of the deviation.** `Phi_+ = sup_pi (Q_pi - Q_hat_pi)` and
//!    `Phi_- = sup_pi (Q_hat_pi - Q_pi)`. Symmetrisation gives `E Phi_+- <= 2 R_n`.
//!    - McDiarmid (one sample moves `Phi` by at most `B / n`):
//!      `Phi <= E Phi + B sqrt(t / (2n))`.
//!    - Bousquet's form of Talagrand's inequality (i.i.d. samples, `f - E f <= B`, variance
//!      `<= sigma^2`): `Phi <= E Phi + sqrt(2t (sigma^2 + 2 B E Phi) / n) + B t / (3n)`.
//! 3. **From `R_n` to `R_hat`.**
//!    - McDiarmid (one sample moves `R_hat` by at most `B / n`): `R_n <= R_hat + B sqrt(t / (2n))`.
//!    - Self-bounding: `Z = 2 n R_hat / B` is a conditional Rademacher average of functions in
//!      `[-1, 1]`, so `0 <= Z - Z_(j) <= 1` and `sum_j (Z - Z_(j)) <= Z` (with `Z_(j)` the
//!      same without sample `j`; for the last, take the maximiser `pi*(sigma)` of the full sum:
//!      `sum_j Z_(j) >= E sum_j sum_{l != j} sigma_l g_pi*(x_l) = (n - 1) Z`). Its lower tail
//!      `P(Z <= E Z - s) <= exp(-s^2 / (2 E Z))` solved for `E Z` gives
//!      `R_n <= R_hat + B t / (2n) + sqrt((B t / (2n))^2 + B t R_hat / n)`.
//! 4. **From `R_hat` to its Monte Carlo estimate.** `R_mc = (1/S) sum_d sup_pi (1/n) sum_j
//!    sigma_j^(d) g_pi(x_j)` over `S` independent sign vectors is a function of `n S` signs,
//!    each of which moves it by at most `B / (n S)`; McDiarmid gives
//!    `R_hat <= R_mc + B sqrt(t / (2 n S))`. (With `g` centred; that is why `kappa` matters.)
//!
//! ## The forms (each holds for every `a` and every tree at once, w.p. `>= 1 - delta`)
//! Write `R~ = max(0, R_mc + B sqrt(t / (2 n S)))` (events 4, and `R_hat >= 0`).
//! - **Mohri et al., Thm 3.3, two-sided, on `F_a`** (events 1, 2 and 3 by McDiarmid):
//!   `2 R~ + 3 B sqrt(t / (2n))`. With `B = B_C` this is [`JointForm::WorstRange`]; with the
//!   class's own range, [`JointForm::ClassRange`].
//! - **Variance-sensitive** ([`JointForm::Bernstein`]; events 1, 2 by Bousquet, 3 self-bounding):
//!   with `R_bar = R~ + B t / (2n) + sqrt((B t / (2n))^2 + B t R~ / n)`,
//!   `2 R_bar + sqrt(2t (sigma^2 + 4 B R_bar) / n) + B t / (3n)`.
//!   Every step is monotone in the quantity it replaces, so the substitutions are sound.
//!
//! ## The class envelope ([`class_envelope`])
//! For a next state `c'`, `V_pi(o; c')` ranges over every subtree, so
//! `[Vmin(c'), Vmax(c')]` is the optimal and pessimal `H`-step value from the point belief at
//! `c'` (one run of the signed induction with weights `+1` and `-1`). With additive reward noise
//! (`r = Rbar(c, a) + eps`, `|eps| <= e`, `E eps^2 = v`, independent of the rest;
//! [`crate::model::RewardNoise`]):
//! - `lo = min_x [Rbar(c, a) - e + gamma Vmin(c')]` and `hi = max_x [Rbar(c, a) + e + gamma
//!   Vmax(c')]` over the support;
//! - for any constant `kappa`, `Var f_pi <= E (f_pi - kappa)^2 = E (Rbar + gamma V_pi - kappa)^2 + v`,
//!   and since `u -> (Rbar + gamma u - kappa)^2` is convex its maximum over `[Vmin, Vmax]` is at
//!   an end: `sigma^2 = min_kappa E max_{V in {Vmin, Vmax}} (Rbar + gamma V - kappa)^2 + v`,
//!   minimised over `kappa` by golden section (the function is convex in `kappa`).
//!
//! Without a noise model the realised reward is only known to lie in `[r_lo, r_hi]`, and the
//! envelope takes its ends (still valid, looser).
//!
//! ## References
//! - Mohri, Rostamizadeh, Talwalkar (2018), *Foundations of Machine Learning*, 2nd ed., Thm 3.3.
//! - Bousquet (2002), *A Bennett concentration inequality and its application to suprema of
//!   empirical processes*, C. R. Acad. Sci. Paris 334.
//! - Boucheron, Lugosi, Massart (2000), *A sharp concentration inequality with applications*,
//!   Random Structures & Algorithms 16 (self-bounding functions, Rademacher averages); and their
//!   book (2013), *Concentration Inequalities*, Thms 6.12 and 12.9.
//! - Bartlett, Mendelson (2002), *Rademacher and Gaussian complexities*, JMLR 3.

use super::{check_delta, BoundTerms};
use crate::error::{Error, Result};
use crate::model::{ActionId, Explicit};
use crate::policy_tree::{Induction, RootEntry};
use crate::rademacher::exact::exact_sup;
use crate::rademacher::training::TrainingSet;
use crate::rademacher::training::UnitKey;
use crate::rademacher::SignDraws;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// What the joint-class bounds need to know of one model, root action and horizon.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClassEnvelope {
    /// `min f_pi(x)` over every tree and every sample in the support.
    pub lo: f64,
    /// `max f_pi(x)` over every tree and every sample in the support.
    pub hi: f64,
    /// The worst-case interval's ends `r_lo h`, `r_hi h` with `h = (1 - gamma^(H+1)) / (1 - gamma)`.
    pub worst_lo: f64,
    /// See `worst_lo`.
    pub worst_hi: f64,
    /// `sigma^2 >= sup_pi Var f_pi(x)`.
    pub variance: f64,
}

impl ClassEnvelope {
    /// The class's own range `hi - lo`.
    pub fn range(&self) -> f64 {
        self.hi - self.lo
    }

    /// The worst-case range `B_C`.
    pub fn worst_range(&self) -> f64 {
        self.worst_hi - self.worst_lo
    }
}

/// The exact class range and the variance envelope of `F_a` at `horizon` (module docs).
pub fn class_envelope<M: Explicit>(
    m: &M,
    a: ActionId,
    horizon: usize,
    node_cap: u64,
) -> Result<ClassEnvelope> {
    let gamma = m.discount();
    let (r_lo, r_hi) = m.reward_bounds();
    let h = super::horizon_factor(gamma, Some(horizon))?;
    let noise = m.reward_noise();
    let mut init = Vec::new();
    m.initial_distribution(&mut init);
    let mut trans = Vec::new();
    let mut obs = Vec::new();
    let mut values: HashMap<M::State, (f64, f64)> = HashMap::new();
    let mut ind = Induction::new(m, horizon, 1, 2, vec![1.0, -1.0], node_cap)?;
    // (probability, Rbar(c, a), Vmin(c'), Vmax(c')) over the support.
    let mut support = Vec::new();
    for (c, pc) in &init {
        let rbar = m.expected_reward(c, a);
        m.transitions(c, a, &mut trans);
        for (c2, pt) in &trans {
            let key = m.abstract_state(c2, horizon);
            let (vmin, vmax) = match values.get(&key) {
                Some(&v) => v,
                None => {
                    let v = if horizon == 0 {
                        (0.0, 0.0)
                    } else {
                        m.observations(a, c2, &mut obs);
                        let g = ind.sup(&[RootEntry {
                            obs: obs[0].0,
                            state: c2.clone(),
                            source: 0,
                            weight: 1.0,
                        }])?;
                        (-g[1], g[0])
                    };
                    values.insert(key, v);
                    v
                }
            };
            support.push((pc * pt, rbar, vmin, vmax));
        }
    }
    // The realised reward around its mean: `rbar + [-e, e]`, or the global range without a
    // noise model.
    let ends = |rbar: f64| match noise {
        Some(nz) => (rbar - nz.bound, rbar + nz.bound),
        None => (r_lo, r_hi),
    };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(_, rbar, vmin, vmax) in &support {
        let (rl, rh) = ends(rbar);
        lo = lo.min(rl + gamma * vmin);
        hi = hi.max(rh + gamma * vmax);
    }
    let second_moment = |kappa: f64| -> f64 {
        support
            .iter()
            .map(|&(p, rbar, vmin, vmax)| {
                let worst = match noise {
                    Some(_) => [rbar + gamma * vmin, rbar + gamma * vmax]
                        .iter()
                        .map(|v| (v - kappa).powi(2))
                        .fold(0.0, f64::max),
                    None => [r_lo, r_hi]
                        .iter()
                        .flat_map(|r| [r + gamma * vmin, r + gamma * vmax])
                        .map(|v| (v - kappa).powi(2))
                        .fold(0.0, f64::max),
                };
                p * worst
            })
            .sum::<f64>()
            + noise.map_or(0.0, |nz| nz.variance)
    };
    let variance = golden_min(second_moment, lo, hi);
    let out = ClassEnvelope {
        lo,
        hi,
        worst_lo: r_lo * h,
        worst_hi: r_hi * h,
        variance,
    };
    for (name, v) in [("class range", out.range()), ("variance", out.variance)] {
        if !v.is_finite() {
            return Err(Error::invalid(
                "class envelope",
                format!("the {name} is {v}: the model's rewards overflow"),
            ));
        }
    }
    Ok(out)
}

/// The minimum of a convex function on `[a, b]` by golden section; evaluated at the
/// bracket's end as well, so the value returned is attained.
fn golden_min(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let mut best = f(a).min(f(b));
    for _ in 0..100 {
        let x1 = b - r * (b - a);
        let x2 = a + r * (b - a);
        let (f1, f2) = (f(x1), f(x2));
        best = best.min(f1).min(f2);
        if f1 <= f2 {
            b = x2;
        } else {
            a = x1;
        }
    }
    best
}

/// The Monte Carlo estimate of the same-sample `R_hat`, kept in a form that can be centred at
/// any constant: `R_mc(kappa) = raw - kappa * sign_mean`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SameSampleRademacher {
    /// Mean over draws of `sup_pi (1/n) sum_j sigma_j f_pi(x_j)`.
    pub raw: f64,
    /// Mean over draws of `(1/n) sum_j sigma_j`.
    pub sign_mean: f64,
    /// Sign draws `S`.
    pub draws: usize,
    /// Samples `n`.
    pub n: usize,
}

impl SameSampleRademacher {
    /// `R_mc` for the class centred at `kappa`.
    pub fn centred(&self, kappa: f64) -> f64 {
        self.raw - kappa * self.sign_mean
    }
}

/// `R_hat` of the model's own trees on the samples of `ts`, exact supremum, Monte Carlo signs.
pub fn same_sample_rademacher<M: Explicit>(
    m: &M,
    ts: &TrainingSet<M::State, M::Obs>,
    horizon: usize,
    signs: &SignDraws,
    node_cap: u64,
) -> Result<SameSampleRademacher> {
    let (per_draw, _) = exact_sup(m, ts, horizon, signs, node_cap)?;
    let ones = vec![1.0; ts.len()];
    let sums = signs.weighted_sums(&ones);
    let s = signs.draws() as f64;
    Ok(SameSampleRademacher {
        raw: per_draw.iter().sum::<f64>() / s,
        sign_mean: sums.iter().sum::<f64>() / s,
        draws: signs.draws(),
        n: ts.len(),
    })
}

/// The joint-class forms (module docs). All three are valid for `M_C`'s own trees under
/// (A1)-(A4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JointForm {
    /// Mohri Thm 3.3 on `F_a` with the worst-case range `B_C`.
    WorstRange,
    /// Mohri Thm 3.3 on `F_a` with the class's own exact range.
    ClassRange,
    /// Bousquet + self-bounding `R_hat`, the class's own range and the variance envelope.
    Bernstein,
}

impl JointForm {
    /// Every form, in the order tables print them.
    pub const ALL: [JointForm; 3] = [Self::WorstRange, Self::ClassRange, Self::Bernstein];

    /// A short label for tables and figures.
    pub fn label(self) -> &'static str {
        match self {
            Self::WorstRange => "joint, worst range",
            Self::ClassRange => "joint, class range",
            Self::Bernstein => "joint, Bernstein",
        }
    }
}

/// The smallest of the three forms, as one statement at `delta`: a union bound over the forms,
/// so each is evaluated at `delta / 3` (the record says so in `delta_each`). Taking the
/// minimum of forms each computed at `delta` would hold only at `3 delta`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tightest {
    /// The failure probability each form was evaluated at: `delta / 3`.
    pub delta_each: f64,
    /// The form that was smallest for the action with the largest bound.
    pub form: JointForm,
    /// `max_a min_f bound_{f,a}(delta / 3)`.
    pub terms: BoundTerms,
}

/// [`Tightest`] over root actions: for every action the smallest form at `delta / 3`, then
/// the largest over actions (each form's own union over the actions is inside it).
pub fn tightest(
    per_action: &[(ClassEnvelope, SameSampleRademacher)],
    delta: f64,
) -> Result<Tightest> {
    check_delta(delta)?;
    let actions = per_action.len();
    let delta_each = delta / JointForm::ALL.len() as f64;
    let mut worst: Option<(JointForm, BoundTerms)> = None;
    for (env, r) in per_action {
        let mut best: Option<(JointForm, BoundTerms)> = None;
        for f in JointForm::ALL {
            let t = joint_bound(f, env, r, actions, delta_each)?;
            if best.is_none_or(|(_, b)| t.total < b.total) {
                best = Some((f, t));
            }
        }
        let best = best.expect("three forms");
        if worst.is_none_or(|(_, w)| best.1.total > w.total) {
            worst = Some(best);
        }
    }
    let (form, terms) = worst.ok_or_else(|| Error::range("actions", 0, "a whole number >= 1"))?;
    Ok(Tightest {
        delta_each,
        form,
        terms,
    })
}

/// One form's value for one root action: `env` of the action's class, `r` its same-sample
/// `R_hat` estimate, `actions` the union's `|A|`.
pub fn joint_bound(
    form: JointForm,
    env: &ClassEnvelope,
    r: &SameSampleRademacher,
    actions: usize,
    delta: f64,
) -> Result<BoundTerms> {
    check_delta(delta)?;
    if actions == 0 {
        return Err(Error::range("actions", 0, "a whole number >= 1"));
    }
    if r.n == 0 || r.draws == 0 {
        return Err(Error::range(
            "samples and sign draws",
            0,
            "whole numbers >= 1",
        ));
    }
    let (lo, hi) = match form {
        JointForm::WorstRange => (env.worst_lo, env.worst_hi),
        JointForm::ClassRange | JointForm::Bernstein => (env.lo, env.hi),
    };
    let b = hi - lo;
    let n = r.n as f64;
    let t = (4.0 * actions as f64 / delta).ln();
    let r_tilde =
        (r.centred((lo + hi) / 2.0) + b * (t / (2.0 * n * r.draws as f64)).sqrt()).max(0.0);
    let (complexity, range) = match form {
        JointForm::WorstRange | JointForm::ClassRange => {
            (2.0 * r_tilde, 3.0 * b * (t / (2.0 * n)).sqrt())
        }
        JointForm::Bernstein => {
            let q = b * t / (2.0 * n);
            let r_bar = r_tilde + q + (q * q + b * t * r_tilde / n).sqrt();
            (
                2.0 * r_bar,
                (2.0 * t * (env.variance + 4.0 * b * r_bar) / n).sqrt() + b * t / (3.0 * n),
            )
        }
    };
    Ok(BoundTerms {
        complexity,
        range,
        total: complexity + range,
    })
}

/// Per root action, the class envelope and the same-sample `R_hat` of `n` fresh samples.
pub type PerAction = Vec<(ClassEnvelope, SameSampleRademacher)>;

/// Draw `n` samples of every root action of `m` (streams keyed by `unit` with that action),
/// compute the same-sample `R_hat` over `sigma_draws` sign vectors, and return it per action
/// beside `envelopes[a]`, with each form's largest value over the actions (the bound on
/// `max_a sup_pi |Q_pi - Q_hat_pi|`), in [`JointForm::ALL`] order.
#[allow(clippy::too_many_arguments)]
pub fn joint_forms_at<M: Explicit + crate::model::Generative>(
    m: &M,
    envelopes: &[ClassEnvelope],
    n: usize,
    horizon: usize,
    sigma_draws: usize,
    delta: f64,
    seed: u64,
    unit: UnitKey,
    node_cap: u64,
) -> Result<(PerAction, Vec<(JointForm, BoundTerms)>)> {
    use crate::rademacher::training::keyed_training_set;
    use crate::rng::{stream, Purpose};
    use rayon::prelude::*;
    if n == 0 {
        return Err(Error::range("n", 0, "whole numbers >= 1 (samples)"));
    }
    let actions = m.num_actions();
    // Checked before any draw: the training sets and sign draws of every action at once.
    let threads = rayon::current_num_threads().min(actions.max(1)) as f64;
    crate::limits::Limits::current().memory(
        "the joint forms",
        "--n x --sigma-draws",
        threads * n as f64 * (256.0 + 8.0 * sigma_draws as f64),
    )?;
    let per_action = (0..actions)
        .into_par_iter()
        .map(|a| {
            let key = UnitKey { action: a, ..unit };
            let ts = keyed_training_set(m, seed, Purpose::Validation, n, &key);
            let c = key.coords();
            let signs =
                SignDraws::monte_carlo(n, sigma_draws, &mut stream(seed, Purpose::Signs, &c))?;
            Ok((
                envelopes[a],
                same_sample_rademacher(m, &ts, horizon, &signs, node_cap)?,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    let forms = forms_over_actions(&per_action, delta)?;
    Ok((per_action, forms))
}

/// Each form at `delta`, the largest over the root actions of its per-action bound (the union
/// over actions is inside each form).
pub fn forms_over_actions(
    per_action: &[(ClassEnvelope, SameSampleRademacher)],
    delta: f64,
) -> Result<Vec<(JointForm, BoundTerms)>> {
    let actions = per_action.len();
    JointForm::ALL
        .iter()
        .map(|&f| {
            let worst = per_action
                .iter()
                .map(|(e, r)| joint_bound(f, e, r, actions, delta))
                .collect::<Result<Vec<_>>>()?
                .into_iter()
                .max_by(|x, y| x.total.total_cmp(&y.total))
                .ok_or_else(|| Error::range("actions", 0, "a whole number >= 1"))?;
            Ok((f, worst))
        })
        .collect()
}
