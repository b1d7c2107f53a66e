//! # Errors
//!
//! Every error names the offending value and what is allowed, so the CLI can print it as a
//! single line. The library never panics on user input.

use thiserror::Error;

/// The crate's error type.
#[derive(Debug, Error)]
pub enum Error {
    /// A parameter outside its allowed range.
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// Parameter name as the user knows it (a flag or a JSON field).
        name: String,
        /// The value given, formatted.
        value: String,
        /// The allowed range or set, in words.
        allowed: String,
    },
    /// Input that cannot be parsed or is inconsistent.
    #[error("invalid {what}: {detail}")]
    Invalid {
        /// What was being read.
        what: String,
        /// Why it is rejected.
        detail: String,
    },
    /// A computation that would exceed a resource cap.
    #[error("{what} would need about {needed} {unit}, above the cap of {cap}; {hint}")]
    TooLarge {
        /// What was requested.
        what: String,
        /// Estimated need.
        needed: String,
        /// Unit of the estimate.
        unit: String,
        /// The cap.
        cap: String,
        /// What to do instead.
        hint: String,
    },
    /// Reading or writing a file.
    // The cause is part of the message and not a `#[source]`, so the CLI's error chain names
    // it once.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: String,
        /// The underlying error.
        cause: std::io::Error,
    },
    /// A JSON file that does not parse.
    #[error("{path}: not valid JSON for {what}: {cause}")]
    Json {
        /// The file.
        path: String,
        /// What it should hold.
        what: String,
        /// The parser's message.
        cause: serde_json::Error,
    },
    /// The run was asked to stop ([`crate::limits::request_interrupt`]: Ctrl-C in Python).
    #[error("interrupted: the run stopped between units at the caller's request")]
    Interrupted,
}

/// Result alias.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Shorthand for [`Error::OutOfRange`].
    pub fn range(name: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> Self {
        Error::OutOfRange {
            name: name.to_string(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(what: impl Into<String>, detail: impl Into<String>) -> Self {
        Error::Invalid {
            what: what.into(),
            detail: detail.into(),
        }
    }
}

/// Check that a finite `value` lies between `lo` and `hi`, each end included or not, naming it
/// and the interval in the error otherwise.
fn check_interval(
    name: &str,
    value: f64,
    (lo, lo_in): (f64, bool),
    (hi, hi_in): (f64, bool),
) -> Result<()> {
    let above = if lo_in { value >= lo } else { value > lo };
    let below = if hi_in { value <= hi } else { value < hi };
    if value.is_finite() && above && below {
        return Ok(());
    }
    let (open, close) = (if lo_in { '[' } else { '(' }, if hi_in { ']' } else { ')' });
    Err(Error::range(
        name,
        num(value),
        format!("{open}{}, {}{close}", num(lo), num(hi)),
    ))
}

/// Check that `value` lies in `[lo, hi]` (inclusive), naming it in the error otherwise.
pub fn check_closed(name: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    check_interval(name, value, (lo, true), (hi, true))
}

/// A number as a person reads it: plain, or in exponent form when very large or small.
pub fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Largest magnitude of a model's numbers (rewards, noise, scales): sums over many steps and
/// samples then stay far from overflow.
pub const MAX_MAGNITUDE: f64 = 1e9;

/// Check that `value` lies in `[0, MAX_MAGNITUDE]`.
pub fn check_nonneg(name: &str, value: f64) -> Result<()> {
    check_closed(name, value, 0.0, MAX_MAGNITUDE)
}

/// Check that a count lies in `lo..=hi`.
pub fn check_count(name: &str, value: usize, lo: usize, hi: usize) -> Result<()> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(Error::range(name, value, format!("{lo}..={hi}")))
    }
}

/// Check that `value` lies in `[lo, hi)`.
pub fn check_half_open(name: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    check_interval(name, value, (lo, true), (hi, false))
}

/// Check that `value` lies in `(lo, hi)`.
pub fn check_open(name: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    check_interval(name, value, (lo, false), (hi, false))
}
