//! # The names a researcher needs, in one import
//!
//! ```
//! use rademacher::prelude::*;
//! ```
//!
//! brings the model traits, the object-factored domain trait and its derived models, the
//! partitions, the analysis drivers (estimate, bound, validate), the planners and their
//! parameters, and the crate's error type. `examples/light_bulbs.rs` uses nothing else.
//!
//! The entry points, for one domain of your own (`D: ObjectDomain`):
//! - [`estimate_unit_on`]: `R_hat` of every factor and root action of a factorisation;
//! - [`joint_rows_on`]: Theorem 1's forms valid for `M_C`'s own trees;
//! - [`validate_row_on`]: every bound against the exact joint deviation;
//! - [`run_trials`]: POMCP or OO-POMCP episodes on the joint model.

pub use crate::bound::joint::JointForm;
pub use crate::bound::{BoundForm, BoundTerms};
pub use crate::error::{Error, Result};
pub use crate::experiment::bound::{joint_rows_on, JointParams, JointRow};
pub use crate::experiment::estimate::{estimate_unit_on, EstimateParams, SupMode, UnitResult};
pub use crate::experiment::validate::{validate_row_on, ValidateParams, ValidateRow, Variant};
pub use crate::model::object::{
    Factorisation, JointModel, ObjState, ObjectDomain, ProductModel, RewardScale, Value,
};
pub use crate::model::partition::Partition;
pub use crate::model::{
    ActionId, Explicit, Factored, Generative, ObjectFactored, ObjectHints, Pomdp, SearchHints, Step,
};
pub use crate::params::{Checked, ParamGuard};
pub use crate::planner::despot::DespotParams;
pub use crate::planner::episode::{run_trials, TrialResult};
pub use crate::planner::fv::{FvBackup, FvParams};
pub use crate::planner::{Budget, Knowledge, PlannerKind, Rollout, SearchParams};
pub use crate::rademacher::SigmaMode;
