//! # The experiment layer: the drivers, their parameters and records
//!
//! The drivers (estimate, the bounds, validation, the planner-error check, plan runs and the
//! sweeps) are generic over any [`crate::model::object::ObjectDomain`]; a record names its
//! domain with a [`DomainSpec`] ([`crate::domains::spec`]), and
//! [`with_domain!`](crate::with_domain) builds the domain from it and runs generic code on it.

pub mod bound;
pub mod estimate;
pub mod merge;
pub mod normalise;
pub mod plan;
pub mod planner_error;
pub mod runner;
pub mod samples;
pub mod sweep;
pub mod validate;

pub use crate::domains::spec::{reward_range, DomainSpec, RockSampleParams};
