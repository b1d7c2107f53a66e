//! # Empirical Rademacher complexity of policy-tree classes
//!
//! `R_hat(F, T) = E_sigma [ sup_pi (1/k) sum_j sigma_j f_pi(x_j) ]` (the paper's Eq. 2) for the
//! class `F = { f_pi }` of one factor and root action, on a training set `T` of `k` samples.
//!
//! - [`training`]: training sets `T_{i,a}` drawn from a factor's prior and model.
//! - [`signs`]: Monte Carlo or exhaustive sign vectors, and the mean with its standard error.
//! - [`sampled`]: the supremum over `P` random trees (the paper's), a lower bound.
//! - [`exact`]: the supremum over every tree, by backward induction (ours).
//! - [`massart`]: Massart's finite-class upper bound.
//! - [`estimator`]: all of these for one class: [`estimate_set`] and its [`SupMode`].
//! - The driver behind `rademacher estimate` ([`crate::experiment::estimate`]) runs units of
//!   instance x factorisation x horizon on any domain, in parallel, reproducible, resumable.
//!
//! ## References
//! - Bartlett, Mendelson (2002), *Rademacher and Gaussian complexities*.
//! - Massart (2000), *Some applications of concentration inequalities to statistics*.

pub mod estimator;
pub mod exact;
pub mod massart;
pub mod sampled;
pub mod signs;
pub mod training;

pub use estimator::{estimate_set, Estimator, SetResult, SupMode};
pub use signs::{MeanSe, SigmaMode, SignDraws};
pub use training::{draw_training_set, Sample, TrainingSet};
