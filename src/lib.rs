//! # rademacher
//!
//! How factoring a belief by objects changes the sample complexity of online POMDP planning,
//! measured on the seed paper's Appendix B domain, on Rock Sample, and on any domain stated
//! once through [`model::object::ObjectDomain`] (see `examples/light_bulbs.rs`).
//!
//! - [`model`]: the POMDP traits (generative, explicit, object-factored), partitions of
//!   objects, and the model checker.
//! - [`domains`]: the Appendix B toy OO-POMDP, Tiger, Rock Sample and Joint Rock Sample.
//! - [`policy_tree`]: counting, enumerating, sampling and exactly evaluating policy trees, and
//!   the signed backward induction over all trees.
//! - [`rademacher`]: training sets, sign draws, the sampled and exact suprema, Massart's bound.
//! - [`bound`]: Theorem 1 (verbatim and per-factor), its inversion, validation against the
//!   exact uniform deviation, and the planner-error check.
//! - [`planner`]: POMCP and OO-POMCP, one tree search over a [`planner::belief::Belief`].
//! - [`experiment`]: the layer that names domains ([`domains::spec::DomainSpec`]), the estimate
//!   and plan drivers, the runner (resume, `--shard`, merge) and the figures' sweeps.
//! - [`params`]: checked parameter sets.
//! - [`plot`]: the figures, drawn from result JSON.
//! - [`io`], [`kernels`], [`rng`]: versioned JSON, vector kernels, seeded portable streams.
//! - [`cli`]: the command line, as a library: [`cli::record`] runs a command line and returns
//!   the JSON record it writes (the Python package's way in).
//! - [`prelude`]: the traits, models, drivers and planners in one import; the entry points
//!   [`estimate_unit_on`], [`joint_rows_on`], [`validate_row_on`] and [`run_trials`] are also
//!   at the crate root.
//!
//! The modules are built in floors (`cli` above `figures` above `plot` above `experiment`
//! above `bound`, `planner` and `rademacher`, above `domains` and `policy_tree`, above `model`,
//! above the base); `tests/layering.rs` checks that no import goes up a floor.
//!
//! ## References
//! - The seed paper: *OO-POMCP: Robust Multi-Object Planning for Object-Oriented POMDPs*.
//! - Bartlett, Mendelson (2002), *Rademacher and Gaussian complexities*.

#![warn(missing_docs)]
#![warn(missing_debug_implementations)]

pub mod bound;
pub mod cli;
pub mod domains;
pub mod error;
pub mod experiment;
pub mod figures;
pub mod io;
pub mod kernels;
pub mod limits;
pub mod model;
pub mod params;
pub mod planner;
pub mod plot;
pub mod policy_tree;
pub mod prelude;
pub mod rademacher;
pub mod rng;
pub mod stats;

pub use error::{Error, Result};
pub use experiment::bound::joint_rows_on;
pub use experiment::estimate::estimate_unit_on;
pub use experiment::validate::validate_row_on;
pub use planner::episode::run_trials;

/// The README's Rust example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

/// The crate version, recorded in every JSON output.
pub const CRATE_VERSION: &str = env!("CARGO_PKG_VERSION");
