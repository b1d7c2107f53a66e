//! # Cassandra's `.pomdp` format: read, check, write
//!
//! A `.pomdp` file is a flat POMDP: `discount`, `values` (reward or cost), `states`, `actions`
//! and `observations` (counts or names), `start`, then `T:`, `O:` and `R:` entries with `*`
//! wildcards, each in its single-entry, row and matrix forms (`uniform`, `identity` and, for a
//! transition row, `reset` where the format allows them). Later entries overwrite earlier
//! ones. [`parse`] reads one into dense [`PomdpTables`] in time linear in the file and in the
//! cells its live entries write, both checked against the ceilings before they are spent; an
//! error names the file's line and column and what was expected. After parsing, a probability
//! row that does not sum to 1 within 1e-5 (pomdp-solve's and SARSOP's tolerance) is an error
//! naming the row, and a row within it is divided by its sum. A discount of 1 is read: the
//! planners then run to a finite depth and episode length, which their records state.
//! [`write`] writes any explicit model with a finite reachable state space.
//!
//! The crate runs a file as an object-factored domain of one object, the whole state
//! ([`FileModel`]): every planner and the one-factor analysis apply. Rewards that depend on
//! the next state or the observation (`R: a : s : s' : o`) enter as their expectation given
//! `(s, a)`, `sum_{s', o} T O R`: every policy's value is unchanged, but a simulated step
//! earns that expectation rather than the entry the draw lands on.

mod model;
mod parse;
mod resolve;
mod write;

pub use model::{FileBelief, FileModel};
pub use parse::{parse, MAX_COUNT, MAX_ENTRIES};
pub use resolve::ROW_TOLERANCE;
pub use write::write;

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::hash::Hasher;
use std::path::Path;

/// A plan run's `.pomdp` file: its path as given, and the FNV-1a 64 digest of its bytes, so
/// that a record is reused or resumed only on the file it was made from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PomdpSpec {
    /// The file.
    pub file: String,
    /// `fnv1a64:` and 16 hex digits.
    pub digest: String,
}

/// The digest [`PomdpSpec`] records, of `bytes`.
pub fn digest(bytes: &[u8]) -> String {
    let mut h = fnv::FnvHasher::default();
    h.write(bytes);
    format!("fnv1a64:{:016x}", h.finish())
}

impl PomdpSpec {
    /// The spec of the file at `path`, digest computed now.
    pub fn of(path: &Path) -> Result<Self> {
        let bytes = read(path)?;
        Ok(Self {
            file: path.display().to_string(),
            digest: digest(&bytes),
        })
    }

    /// Read and check the file, refusing it when its bytes are not the ones digested.
    pub fn load(&self) -> Result<PomdpTables> {
        let bytes = read(Path::new(&self.file))?;
        let now = digest(&bytes);
        if now != self.digest {
            return Err(Error::invalid(
                format!("pomdp file {}", self.file),
                format!(
                    "has digest {now}, not the record's {}: the file changed since the record was made",
                    self.digest
                ),
            ));
        }
        let text = String::from_utf8(bytes).map_err(|_| {
            Error::invalid(format!("pomdp file {}", self.file), "is not UTF-8 text")
        })?;
        parse(&text, &self.file)
    }
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|cause| Error::Io {
        path: path.display().to_string(),
        cause,
    })
}

/// A parsed `.pomdp` file, as dense tables (rewards, costs negated).
#[derive(Debug, Clone, PartialEq)]
pub struct PomdpTables {
    /// Discount, in `[0, 1]`.
    pub discount: f64,
    /// State names (`"0"`, `"1"`, ... when the file gives a count).
    pub states: Vec<String>,
    /// Action names.
    pub actions: Vec<String>,
    /// Observation names.
    pub observations: Vec<String>,
    /// The start distribution over states.
    pub start: Vec<f64>,
    /// `T(s' | s, a)` at `(a * S + s) * S + s'`.
    pub t: Vec<f64>,
    /// `O(o | s', a)` at `(a * S + s') * O + o`.
    pub o: Vec<f64>,
    /// `E[R | s, a] = sum_{s', o} T(s' | s, a) O(o | s', a) R(a, s, s', o)` at `a * S + s`
    /// (costs negated).
    pub reward: Vec<f64>,
}

impl PomdpTables {
    /// Read and check the file at `path`.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|cause| Error::Io {
            path: path.display().to_string(),
            cause,
        })?;
        parse(&text, &path.display().to_string())
    }

    /// `(states, actions, observations)`.
    pub fn sizes(&self) -> (usize, usize, usize) {
        (
            self.states.len(),
            self.actions.len(),
            self.observations.len(),
        )
    }

    /// `T(s' | s, a)`.
    pub fn transition(&self, a: usize, s: usize, s2: usize) -> f64 {
        let (ns, ..) = self.sizes();
        self.t[(a * ns + s) * ns + s2]
    }

    /// `O(o | s', a)`.
    pub fn observation(&self, a: usize, s2: usize, o: usize) -> f64 {
        let (ns, _, no) = self.sizes();
        self.o[(a * ns + s2) * no + o]
    }

    /// `E[R | s, a]`.
    pub fn expected_reward(&self, a: usize, s: usize) -> f64 {
        self.reward[a * self.states.len() + s]
    }
}

#[cfg(test)]
mod tests;
