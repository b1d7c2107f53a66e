//! # Domains
//!
//! Each domain implements the traits of [`crate::model`], so the estimators, the model checker
//! and the planners run on it unchanged.
//!
//! - [`line_sense`]: the Appendix B toy OO-POMDP behind the paper's Figure 2.
//! - [`tiger`]: the Tiger problem, for tests and a micro-benchmark.
//! - [`rock_layout`]: Rock Sample's layouts and check accuracies.
//! - [`rock_ceiling`]: Rock Sample's full-information ceiling (exact, an upper bound).
//! - [`rock_sample`]: Rock Sample RS(m, n) and Joint Rock Sample (the paper's Figure 4).
//! - [`cdap`]: Car Driving Among Pedestrians (the paper's Figure 4).
//! - [`indoor_map`]: the text maps MOS runs on, and their loader.
//! - [`mos`]: Multi-Object Search on shipped indoor maps (the paper's Figure 4).
//! - [`pomdp_file`]: Cassandra's `.pomdp` format, read and written.
//! - [`tabular`]: a model of your own from arrays (the Python package's `TabularModel`).
//! - [`spec`]: which domain a record names ([`spec::DomainSpec`]), and [`with_domain!`](crate::with_domain).

pub mod cdap;
pub mod indoor_map;
pub mod line_sense;
pub mod mos;
pub mod pomdp_file;
pub mod rock_ceiling;
pub mod rock_layout;
pub mod rock_sample;
pub mod spec;
pub mod tabular;
pub mod tiger;
