//! # Which domain a run is on
//!
//! A record names its domain with a [`DomainSpec`]; [`with_domain!`](crate::with_domain)
//! builds the domain from it and runs generic code on it. This module and the CLI are the only
//! places that name concrete domains for the analysis.
//!
//! A toy spec serialises as the instance itself, so records of the toy keep their layout.
//!
//! A plan run names its domain with a [`PlanDomain`] (Tiger, Rock Sample, Joint Rock Sample,
//! CDAP, MOS), built into a [`PlanModel`] once; [`with_plan_model!`](crate::with_plan_model)
//! runs generic code on it.

use crate::domains::line_sense::LineSense;
use crate::domains::rock_sample::RockSample;
use crate::domains::tabular::TabularSpec;
use crate::error::{Error, Result};
use crate::model::object::ObjectDomain;
use serde::{Deserialize, Serialize};

mod plan;
pub use plan::*;

/// Rock Sample's parameters.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RockSampleParams {
    /// Grid side `m`.
    pub size: usize,
    /// Rocks `n`.
    pub rocks: usize,
    /// Joint Rock Sample (one check reads every rock).
    pub joint: bool,
    /// Seed of a random layout (sizes other than the standard 7x8 and 11x11).
    pub layout_seed: u64,
}

impl RockSampleParams {
    /// The domain, with its sizes checked.
    pub fn build(&self) -> Result<RockSample> {
        RockSample::new(self.size, self.rocks, self.joint, self.layout_seed)
    }
}

/// The domain of one instance of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum DomainSpec {
    /// The Appendix B toy: the instance's tables.
    Toy(LineSense),
    /// Rock Sample RS(m, n).
    RockSample {
        /// Its parameters.
        rock_sample: RockSampleParams,
    },
    /// A model of the user's own from arrays (`--model FILE`, Python's `TabularModel`), or a
    /// `.pomdp` file read as one (`--pomdp FILE`: the whole state one object).
    Tabular {
        /// Its arrays.
        tabular: TabularSpec,
    },
}

impl DomainSpec {
    /// Rock Sample from its parameters (checked).
    pub fn rock_sample(p: RockSampleParams) -> Result<Self> {
        p.build()?;
        Ok(Self::RockSample { rock_sample: p })
    }

    /// The domain's name, as `--domain` spells it.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Toy(_) => "toy",
            Self::RockSample { .. } => "rocksample",
            Self::Tabular { .. } => "tabular",
        }
    }

    /// Number of objects.
    pub fn num_objects(&self) -> Result<usize> {
        Ok(match self {
            Self::Toy(i) => i.objects,
            Self::RockSample { rock_sample } => rock_sample.build()?.num_objects(),
            Self::Tabular { tabular } => tabular.check()?.0,
        })
    }

    /// How many values the known part can take (Theorem 1's `K` counts them with
    /// `--count-agent-cell`): the toy's cells, Rock Sample's grid cells; a tabular model has
    /// no known part, so one.
    pub fn known_configurations(&self) -> f64 {
        match self {
            Self::Toy(i) => i.locations as f64,
            Self::RockSample { rock_sample } => (rock_sample.size * rock_sample.size) as f64,
            Self::Tabular { .. } => 1.0,
        }
    }

    /// The toy instance, or an error naming `what` needs it.
    pub fn toy(&self, what: &str) -> Result<&LineSense> {
        match self {
            Self::Toy(i) => Ok(i),
            other => Err(Error::invalid(
                "--domain",
                format!(
                    "{what} runs on the toy domain only, not on {}",
                    other.name()
                ),
            )),
        }
    }
}

/// Run `$body` with `$d` bound to an `Arc` of the domain that `$spec` names (each arm is
/// compiled for its own domain type).
#[macro_export]
macro_rules! with_domain {
    ($spec:expr, |$d:ident| $body:expr) => {
        match $spec {
            $crate::domains::spec::DomainSpec::Toy(inst) => {
                // Checked as Rock Sample's parameters are by `build`: a record read from a
                // file may hold tables that do not fit its own sizes.
                inst.validate()?;
                let $d = ::std::sync::Arc::new(inst.clone());
                $body
            }
            $crate::domains::spec::DomainSpec::RockSample { rock_sample } => {
                let $d = ::std::sync::Arc::new(rock_sample.build()?);
                $body
            }
            $crate::domains::spec::DomainSpec::Tabular { tabular } => {
                let $d =
                    ::std::sync::Arc::new($crate::domains::tabular::Tabular::new(tabular.clone())?);
                $body
            }
        }
    };
}

/// The one-step reward range of a domain's joint model, `R_max` of Theorem 1.
pub fn reward_range<D: ObjectDomain>(d: &D) -> f64 {
    let all: Vec<usize> = (0..d.num_objects()).collect();
    let (lo, hi) = d.reward_bounds(&all, 1);
    hi - lo
}
