//! # Checked parameter sets
//!
//! A parameter set reaches an algorithm only as [`Checked<P>`], which only a check can make
//! (linfa's `ParamGuard` pattern). Users build the plain set (its fields are public, it
//! serialises into records), then call [`ParamGuard::check`], or the set's own `check_for`
//! where the check needs context (such as the number of objects). Errors name the parameter as
//! the set spells it (`samples`, `max_depth`), not a command-line flag.
//!
//! ```
//! use rademacher::params::ParamGuard;
//! use rademacher::planner::{Budget, SearchParams};
//!
//! let mut p = SearchParams::new(Budget::Sims(100));
//! p.ucb = -1.0;
//! let err = p.check().unwrap_err().to_string();
//! assert!(err.contains("ucb = -1"), "{err}");
//! p.ucb = 10.0;
//! let checked = p.check().unwrap();
//! assert_eq!(checked.ucb, 10.0); // a checked set reads like the plain one
//! ```

use crate::error::Result;
use serde::Serialize;
use std::ops::Deref;

/// A parameter set that passed its check.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(transparent)]
pub struct Checked<P>(P);

impl<P> Checked<P> {
    /// Only a check makes one.
    pub(crate) fn new(p: P) -> Self {
        Self(p)
    }

    /// The plain set.
    pub fn into_inner(self) -> P {
        self.0
    }
}

impl<P> Deref for Checked<P> {
    type Target = P;
    fn deref(&self) -> &P {
        &self.0
    }
}

/// A parameter set with a context-free check.
/// ```
/// use rademacher::params::ParamGuard;
/// use rademacher::planner::{Budget, SearchParams};
///
/// let mut sp = SearchParams::new(Budget::Sims(1000));
/// assert!(sp.check_ref().is_ok());
/// sp.ucb = -1.0;
/// assert!(sp.check().unwrap_err().to_string().contains("ucb = -1"));
/// ```
pub trait ParamGuard: Sized {
    /// Check every parameter against its allowed range.
    fn check_ref(&self) -> Result<()>;

    /// The checked set.
    fn check(self) -> Result<Checked<Self>> {
        self.check_ref()?;
        Ok(Checked::new(self))
    }
}
