//! # Files and progress
//!
//! - [`write`](mod@write): the output policy (atomic replacement of files, devices and FIFOs written in
//!   place, symlinks followed, temporary files always removed); [`write_json_atomic`] and
//!   [`print_json`] write records through it.
//! - [`read_json`]: read a JSON file into a type, naming the file in any error.
//! - [`progress_bar`]: the one progress-bar factory; hidden with `--quiet` or without a terminal.
//! - [`Header`]: the fields every JSON output starts with.

use crate::error::{Error, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::Path;

pub mod write;
pub use write::{check_output, Destination};

/// The fields every JSON output records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Schema version of this kind of record.
    pub schema_version: u32,
    /// What the record holds (`estimate`, `bound`, `validate`, ...).
    pub kind: String,
    /// The crate version that wrote it.
    pub crate_version: String,
    /// The generator behind every random number.
    pub rng: String,
    /// The master seed.
    pub seed: u64,
}

impl Header {
    /// A header for `kind` at `schema_version` with `seed`.
    pub fn new(kind: &str, schema_version: u32, seed: u64) -> Self {
        Self {
            schema_version,
            kind: kind.to_string(),
            crate_version: crate::CRATE_VERSION.to_string(),
            rng: crate::rng::RNG_NAME.to_string(),
            seed,
        }
    }

    /// Check that a loaded header is of `kind` and `schema_version`.
    pub fn expect(&self, path: &Path, kind: &str, schema_version: u32) -> Result<()> {
        if self.kind != kind {
            return Err(Error::invalid(
                format!("file {}", path.display()),
                format!("holds a '{}' record, expected '{kind}'", self.kind),
            ));
        }
        if self.schema_version != schema_version {
            return Err(Error::range(
                &format!("schema_version of {}", path.display()),
                self.schema_version,
                format!("{schema_version} (this build's {kind} schema)"),
            ));
        }
        Ok(())
    }
}

/// Serialise `value` as pretty JSON to `path` under the [output policy](mod@write) (`-` is standard
/// output), durably (synced to disk), after [`check_finite`]: no record is written that holds a
/// non-finite number.
pub fn write_json_atomic<T: Serialize + DeserializeOwned>(path: &Path, value: &T) -> Result<()> {
    check_finite(value, &format!("output {}", path.display()))?;
    write::write_bytes(path, &pretty(value)?, true)
}

/// Print `value` as pretty JSON on standard output, after the same [`check_finite`] as a file.
pub fn print_json<T: Serialize + DeserializeOwned>(value: &T) -> Result<()> {
    write_json_atomic(Path::new("-"), value)
}

/// [`write_json_atomic`] for an export that has no record type to read back into (the training
/// sets of `--export-samples`, whose numbers come from range-checked instances).
pub fn write_export<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    write::write_bytes(path, &pretty(value)?, true)
}

fn pretty<T: Serialize + ?Sized>(value: &T) -> Result<Vec<u8>> {
    let mut text = serde_json::to_vec_pretty(value)
        .map_err(|e| Error::invalid("JSON output", e.to_string()))?;
    text.push(b'\n');
    Ok(text)
}

/// Refuse a value that holds a non-finite number. JSON has no NaN or infinity (serde_json
/// writes them as `null`), so the value must read back as its own type: a `null` where a
/// number belongs fails, and names where.
pub fn check_finite<T: Serialize + DeserializeOwned>(value: &T, what: &str) -> Result<()> {
    let text =
        serde_json::to_vec(value).map_err(|e| Error::invalid("JSON output", e.to_string()))?;
    serde_json::from_slice::<T>(&text).map(|_| ()).map_err(|e| {
        Error::invalid(
            what,
            format!(
                "it would hold a non-finite number (NaN or infinity) where JSON needs a number ({e})"
            ),
        )
    })
}

/// A snapshot of a run in progress: compact JSON, renamed into place but not synced. A rename
/// is atomic, so an interrupted process never leaves a torn file; only a power cut could lose
/// the last snapshot, and the final record is always written with [`write_json_atomic`]. A
/// device, FIFO or socket gets no snapshots, only the final record, once: a reader of a pipe
/// sees one whole document.
pub fn write_json_snapshot<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    if matches!(write::destination(path)?, write::Destination::InPlace(_)) {
        return Ok(());
    }
    let mut text =
        serde_json::to_vec(value).map_err(|e| Error::invalid("JSON output", e.to_string()))?;
    text.push(b'\n');
    write::write_bytes(path, &text, false)
}

/// Whether `record`, read from `path`, is what this crate would write for it: the file's JSON
/// equals the record written back. A record from an older build that lacks a field the code
/// now writes (serde filled it with its default) is not current, so a figure recomputes it
/// rather than calling it up to date.
pub fn is_current<T: Serialize>(path: &Path, record: &T) -> bool {
    let Ok(text) = std::fs::read_to_string(path) else {
        return false;
    };
    match (
        serde_json::from_str::<serde_json::Value>(&text),
        serde_json::to_value(record),
    ) {
        (Ok(file), Ok(back)) => file == back,
        _ => false,
    }
}

/// Read `path` as JSON of type `T`; `what` names the expected content in errors.
pub fn read_json<T: DeserializeOwned>(path: &Path, what: &str) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|cause| Error::Io {
        path: path.display().to_string(),
        cause,
    })?;
    serde_json::from_str(&text).map_err(|cause| Error::Json {
        path: path.display().to_string(),
        what: what.to_string(),
        cause,
    })
}

/// [`read_json`], refusing a field that `T` does not know (serde's `deny_unknown_fields` does
/// not combine with the `#[serde(flatten)]` header of the records, so this compares the file
/// with `T` written back: a key of the file that the written-back value lacks, and whose value
/// is not `null`, is unknown). Names the first such field by its path.
pub fn read_json_strict<T: DeserializeOwned + Serialize>(path: &Path, what: &str) -> Result<T> {
    let raw: serde_json::Value = read_json(path, what)?;
    let value: T = serde_json::from_value(raw.clone()).map_err(|cause| Error::Json {
        path: path.display().to_string(),
        what: what.to_string(),
        cause,
    })?;
    let back = serde_json::to_value(&value).map_err(|e| Error::invalid("JSON", e.to_string()))?;
    if let Some(field) = unknown_field(&raw, &back, String::new()) {
        return Err(Error::invalid(
            format!("file {}", path.display()),
            format!("has a field '{field}' that {what} does not have"),
        ));
    }
    Ok(value)
}

fn unknown_field(raw: &serde_json::Value, back: &serde_json::Value, at: String) -> Option<String> {
    use serde_json::Value;
    match (raw, back) {
        (Value::Object(r), Value::Object(b)) => r.iter().find_map(|(k, v)| {
            let here = if at.is_empty() {
                k.clone()
            } else {
                format!("{at}.{k}")
            };
            match b.get(k) {
                None if !v.is_null() => Some(here),
                None => None,
                Some(bv) => unknown_field(v, bv, here),
            }
        }),
        (Value::Array(r), Value::Array(b)) => r
            .iter()
            .zip(b)
            .enumerate()
            .find_map(|(i, (x, y))| unknown_field(x, y, format!("{at}[{i}]"))),
        _ => None,
    }
}

/// Read only the [`Header`] of a JSON output.
pub fn read_header(path: &Path) -> Result<Header> {
    read_json(path, "a rademacher JSON record (schema_version, kind, ...)")
}

/// A progress bar over `total` units: drawn on a terminal; where stderr is not one (a Slurm
/// log, a pipe) a plain line every [`LOG_EVERY`] instead; nothing when `quiet`.
pub fn progress_bar(total: u64, quiet: bool, label: &str) -> ProgressBar {
    let bar = ProgressBar::new(total);
    if quiet {
        bar.set_draw_target(ProgressDrawTarget::hidden());
        return bar;
    }
    let template = if std::io::stderr().is_terminal() {
        "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} (eta {eta})"
    } else {
        bar.set_draw_target(ProgressDrawTarget::term_like_with_hz(
            Box::new(LogLines::default()),
            1,
        ));
        "progress: {prefix} {pos}/{len} units after {elapsed_precise} (eta {eta})"
    };
    bar.set_style(
        ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_prefix(label.to_string());
    bar
}

/// How often a progress line is written where stderr is not a terminal.
pub const LOG_EVERY: std::time::Duration = std::time::Duration::from_secs(30);

/// A progress target for logs: each redraw is a line on stderr, at most one per
/// [`LOG_EVERY`] (the first after one interval, so a short run prints none), with no cursor
/// movement.
#[derive(Debug)]
struct LogLines {
    last: std::sync::Mutex<std::time::Instant>,
}

impl Default for LogLines {
    fn default() -> Self {
        Self {
            last: std::sync::Mutex::new(std::time::Instant::now()),
        }
    }
}

impl LogLines {
    fn line(&self, s: &str) -> std::io::Result<()> {
        let s = s.trim();
        if s.is_empty() {
            return Ok(());
        }
        let mut last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        if last.elapsed() >= LOG_EVERY {
            *last = std::time::Instant::now();
            eprintln!("{s}");
        }
        Ok(())
    }
}

impl indicatif::TermLike for LogLines {
    fn width(&self) -> u16 {
        100
    }
    fn move_cursor_up(&self, _n: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_down(&self, _n: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_right(&self, _n: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn move_cursor_left(&self, _n: usize) -> std::io::Result<()> {
        Ok(())
    }
    fn write_line(&self, s: &str) -> std::io::Result<()> {
        self.line(s)
    }
    fn write_str(&self, s: &str) -> std::io::Result<()> {
        self.line(s)
    }
    fn clear_line(&self) -> std::io::Result<()> {
        Ok(())
    }
    fn flush(&self) -> std::io::Result<()> {
        Ok(())
    }
}
