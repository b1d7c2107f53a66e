//! # Object-factored domains, stated once, and the models derived from them
//!
//! A domain ([`ObjectDomain`]) states its dynamics once: a known part (the agent's cell, the
//! robot's position), objects with finite domains, per-object transitions, the reward as a
//! shared term plus what a group of objects earns, and how a group of objects is read. From it
//! the crate derives, for any domain:
//! - [`FactorModel`]: the model `M_i` of one group of objects, as factor `i` of `|C|` factors.
//!   It earns `shared / |C| + group reward` (times an optional scale, [`RewardScale`]) and
//!   reads what [`ObjectDomain::observations`] says the group's objects show; an action aimed
//!   at an object outside the group is read as the domain decides (the toy: one fair coin per
//!   factor; Rock Sample: no reading).
//! - [`ProductModel`]: the product over a partition, one action for all factors, every
//!   factor's reading placed into the joint reading, rewards added. Its policy trees are the
//!   class of Theorem 1's left side for `M_C`.
//! - [`JointModel`]: the joint model (one group holding every object) as an
//!   [`ObjectFactored`] model, for OO-POMCP's per-object belief.
//! - [`Factorisation`]: the factor models of a [`Partition`], for the estimators.
//!
//! Rules a domain must keep, which the derived models rely on:
//! - the readings of different groups combine by [`ObjectDomain::merge`] of their
//!   [`ObjectDomain::place`]d values, and for the group of every object this is the joint
//!   reading (so the product's observation space is the joint model's);
//! - a transition, reward or reading depends only on the known part and the group's own objects.
//!
//! `examples/light_bulbs.rs` is a complete domain in about 100 lines. With one of the crate's
//! domains, deriving `M_C` and reading its parts:
//!
//! ```
//! use rademacher::domains::rock_sample::RockSample;
//! use rademacher::model::object::{Factorisation, ProductModel, RewardScale};
//! use rademacher::model::partition::Partition;
//! use rademacher::model::{Explicit, Factored, Pomdp};
//! use std::sync::Arc;
//!
//! let rs = Arc::new(RockSample::new(4, 4, false, 1).unwrap());
//! let partition = Partition::parse("0,1/2,3", 4).unwrap(); // two factors of two rocks each
//! let m_c = Factorisation::new(rs, &partition, RewardScale::Split).unwrap();
//! assert_eq!(m_c.factors().len(), 2);
//! let product = ProductModel::new(&m_c); // one action for all factors, every reading
//! assert_eq!(product.num_actions(), m_c.factors()[0].num_actions());
//! let (lo, hi) = product.reward_bounds();
//! assert!(lo < hi);
//! ```

use super::forward::forward;
use super::partition::Partition;
use super::{
    ActionId, Explicit, Factored, Generative, ObjectFactored, ObjectHints, Pomdp, RewardNoise,
    SearchHints, Step,
};
use crate::error::{Error, Result};
use rand::{Rng, RngExt};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;
use std::hash::Hash;
use std::sync::Arc;

mod domain;
mod factor;
mod joint;
mod product;
mod state;

pub use domain::*;
pub use factor::*;
pub use joint::*;
pub use product::*;
pub use state::*;
