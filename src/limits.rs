//! # Size ceilings
//!
//! Every size parameter a user sets (samples, sign draws, trees, instances, trials,
//! particles, transforms, n, simulations, steps, depth, horizon, map cells, and the same
//! fields of a figure definition) is checked, before any work, against an estimate of the
//! memory and the time the run needs. A run whose estimate exceeds the [`Limits`] in force is
//! refused in one line that names the parameter, the estimate and the limit.
//!
//! - **Memory**: the smaller of the machine's available memory (`MemAvailable` in
//!   `/proc/meminfo`, where there is one) and [`DEFAULT_MAX_MEMORY_GIB`] GiB, or
//!   `--max-memory GIB`; either way at most the process's own address-space limit
//!   (`RLIMIT_AS`, `ulimit -v`) less what the process already maps and a margin for its
//!   allocator and threads ([`process_headroom`]).
//! - **Time**: [`DEFAULT_MAX_HOURS`] hours, or `--max-hours H`.
//!
//! The estimates are models fitted to measurements on the development machine (2 cores,
//! December 2026; see `docs` and the constants below), with the time divided by
//! [`SPEED_MARGIN`] so that a machine that many times faster is not refused a run it could
//! finish: they refuse only what is far out of reach, and never a run the crate's own
//! figures make. A legitimate run that a ceiling refuses can raise it with the flag.
//!
//! Under a time budget (`plan --time-ms`) the search tree grows with the clock, not with a
//! count; [`Limits::max_tree_sims`] caps it so that it stops growing before it outgrows the
//! memory limit.

use crate::error::{Error, Result};
use std::sync::{OnceLock, RwLock};

/// The default memory ceiling, in GiB, when the machine has more available.
pub const DEFAULT_MAX_MEMORY_GIB: f64 = 8.0;

/// The default time ceiling, in hours.
pub const DEFAULT_MAX_HOURS: f64 = 24.0;

/// How many times faster than the development machine a machine may be before a time
/// estimate would refuse a run it could finish within the ceiling.
pub const SPEED_MARGIN: f64 = 2.0;

/// The ceilings in force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Bytes a run may hold at once.
    pub memory_bytes: f64,
    /// Seconds a run may take.
    pub seconds: f64,
}

static CURRENT: RwLock<Option<Limits>> = RwLock::new(None);

const GIB: f64 = 1024.0 * 1024.0 * 1024.0;

/// The machine's available memory in bytes (`MemAvailable`), where `/proc/meminfo` has it.
pub fn available_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// Address space the process may still map under its `RLIMIT_AS` (`ulimit -v`), where it has
/// one: the limit, less the address space mapped now (`VmSize`), less a margin of 256 MiB plus
/// 64 MiB per thread of the pool, which glibc's allocator reserves per arena. `None` when the
/// process has no such limit.
pub fn process_headroom() -> Option<f64> {
    let mut lim = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit writes one rlimit into the struct it is given.
    if unsafe { libc::getrlimit(libc::RLIMIT_AS, &mut lim) } != 0
        || lim.rlim_cur == libc::RLIM_INFINITY
    {
        return None;
    }
    let mapped = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|t| {
            let line = t.lines().find(|l| l.starts_with("VmSize:"))?.to_string();
            line.split_whitespace().nth(1)?.parse::<f64>().ok()
        })
        .map_or(0.0, |kib| kib * 1024.0);
    let margin = 256.0 * 1024.0 * 1024.0 * (1.0 + rayon::current_num_threads() as f64 / 4.0);
    Some((lim.rlim_cur as f64 - mapped - margin).max(0.0))
}

impl Limits {
    /// The ceilings from the flags: `max_memory_gib` (else the default, capped by the
    /// available memory), never above the process's own limit ([`process_headroom`]), and
    /// `max_hours` (else the default).
    pub fn new(max_memory_gib: Option<f64>, max_hours: Option<f64>) -> Result<Self> {
        if let Some(g) = max_memory_gib {
            if !(g.is_finite() && g > 0.0) {
                return Err(Error::range(
                    "--max-memory",
                    g,
                    "a finite number of GiB > 0",
                ));
            }
        }
        if let Some(h) = max_hours {
            if !(h.is_finite() && h > 0.0) {
                return Err(Error::range(
                    "--max-hours",
                    h,
                    "a finite number of hours > 0",
                ));
            }
        }
        let memory_bytes = match max_memory_gib {
            Some(g) => g * GIB,
            None => {
                let d = DEFAULT_MAX_MEMORY_GIB * GIB;
                available_memory().map_or(d, |a| a.min(d))
            }
        };
        let memory_bytes = process_headroom().map_or(memory_bytes, |h| memory_bytes.min(h));
        Ok(Self {
            memory_bytes,
            seconds: max_hours.unwrap_or(DEFAULT_MAX_HOURS) * 3600.0,
        })
    }

    /// Make these the ceilings for every later check in this process.
    pub fn install(self) {
        if let Ok(mut c) = CURRENT.write() {
            *c = Some(self);
        }
    }

    /// The ceilings in force: those installed, else the defaults (the available memory is
    /// read once per process).
    pub fn current() -> Self {
        if let Some(l) = CURRENT.read().ok().and_then(|c| *c) {
            return l;
        }
        static DEFAULT: OnceLock<Limits> = OnceLock::new();
        *DEFAULT.get_or_init(|| {
            Self::new(None, None).unwrap_or(Self {
                memory_bytes: DEFAULT_MAX_MEMORY_GIB * GIB,
                seconds: DEFAULT_MAX_HOURS * 3600.0,
            })
        })
    }

    /// Refuse `bytes` of memory above the ceiling; `what` names the run and `param` the
    /// parameter that drives the estimate.
    pub fn memory(&self, what: &str, param: &str, bytes: f64) -> Result<()> {
        if bytes.is_finite() && bytes <= self.memory_bytes {
            return Ok(());
        }
        Err(Error::TooLarge {
            what: format!("{what} ({param})"),
            needed: human_bytes(bytes),
            unit: "of memory".into(),
            cap: format!(
                "{} (the smallest of the available memory, the process's limit, ulimit -v, and --max-memory, default {DEFAULT_MAX_MEMORY_GIB} GiB)",
                human_bytes(self.memory_bytes)
            ),
            hint: format!("lower {param}, or raise --max-memory"),
        })
    }

    /// Refuse an estimated `seconds` (already divided by [`SPEED_MARGIN`]) above the ceiling.
    pub fn time(&self, what: &str, param: &str, seconds: f64) -> Result<()> {
        if seconds.is_finite() && seconds <= self.seconds {
            return Ok(());
        }
        Err(Error::TooLarge {
            what: format!("{what} ({param})"),
            needed: human_seconds(seconds),
            unit: format!("even on a machine {SPEED_MARGIN}x this project's reference one"),
            cap: format!(
                "{} (--max-hours, default {DEFAULT_MAX_HOURS})",
                human_seconds(self.seconds)
            ),
            hint: format!("lower {param}, or raise --max-hours"),
        })
    }

    /// The simulations a search tree may take under a time budget before it would outgrow
    /// the memory ceiling, given `bytes_per_sim` (see [`tree_bytes_per_sim`]).
    pub fn max_tree_sims(&self, bytes_per_sim: f64) -> u64 {
        // Half the memory for the tree: the belief and the records need the rest.
        let n = 0.5 * self.memory_bytes / bytes_per_sim.max(1.0);
        if n >= u64::MAX as f64 {
            u64::MAX
        } else {
            (n as u64).max(1)
        }
    }
}

/// Memory one POMCP simulation adds to the search tree, for a model with `actions` actions:
/// a fitted upper model, 112 bytes per child slot. Measured peak resident memory per
/// simulation (one step, 10,000 and 200,000 simulations): Rock Sample (11,11), 17 slots,
/// 1.5 KB (the model gives 1.9 KB); Tiger, 4 slots, 430 bytes (the model gives 448).
pub fn tree_bytes_per_sim(actions: usize) -> f64 {
    112.0 * (actions as f64 + 1.0)
}

/// Seconds one simulated model step takes inside the search, divided by [`SPEED_MARGIN`]:
/// about 0.1 µs measured (Rock Sample (11,11), 200,000 simulations of depth up to 90 in 1.97 s).
pub const SECONDS_PER_SEARCH_STEP: f64 = 1.0e-7 / SPEED_MARGIN;

/// Bytes a run's record holds per finished unit while it runs (the unit in memory and its
/// JSON text in the snapshot), a generous upper model for the plan and estimate units.
pub const BYTES_PER_RECORD_UNIT: f64 = 2048.0;

/// Seconds to serialise and write one byte of a snapshot, divided by [`SPEED_MARGIN`] (about
/// 1 GB/s measured). A run rewrites its record after every unit, so `u` units write about
/// `u^2 / 2` units' worth of JSON in all.
pub const SECONDS_PER_SNAPSHOT_BYTE: f64 = 1.0e-9 / SPEED_MARGIN;

/// The time a run of `units` units spends writing its snapshots, when it writes them.
pub fn snapshot_seconds(units: f64, bytes_per_unit: f64) -> f64 {
    0.5 * units * units * bytes_per_unit * SECONDS_PER_SNAPSHOT_BYTE
}

fn human_bytes(b: f64) -> String {
    if !b.is_finite() {
        return "an unbounded amount".into();
    }
    let units = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut v = b;
    let mut i = 0;
    while v >= 1024.0 && i + 1 < units.len() {
        v /= 1024.0;
        i += 1;
    }
    if i + 1 == units.len() && v >= 1024.0 {
        return format!("{b:.2e} bytes");
    }
    format!("{v:.1} {}", units[i])
}

fn human_seconds(s: f64) -> String {
    if !s.is_finite() {
        return "an unbounded time".into();
    }
    if s < 1.0 {
        format!("{s:.2e} s")
    } else if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else if s < 3.0 * 86400.0 {
        format!("{:.1} h", s / 3600.0)
    } else if s < 1e4 * 365.0 * 86400.0 {
        format!("{:.0} days", s / 86400.0)
    } else {
        format!("{:.1e} years", s / (365.0 * 86400.0))
    }
}

/// Set by [`request_interrupt`], read by [`check_interrupt`].
static INTERRUPT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Ask every run in this process to stop at its next check (between units, trials and
/// sweep points). The Python package calls it on Ctrl-C.
pub fn request_interrupt() {
    INTERRUPT.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Withdraw a [`request_interrupt`], before a new run starts.
pub fn clear_interrupt() {
    INTERRUPT.store(false, std::sync::atomic::Ordering::SeqCst);
}

/// [`Error::Interrupted`] when a stop was asked for.
pub fn check_interrupt() -> Result<()> {
    if INTERRUPT.load(std::sync::atomic::Ordering::SeqCst) {
        Err(Error::Interrupted)
    } else {
        Ok(())
    }
}

/// Whether `e` is (or wraps) [`Error::Interrupted`].
pub fn is_interrupt(e: &anyhow::Error) -> bool {
    e.chain()
        .any(|c| matches!(c.downcast_ref::<Error>(), Some(Error::Interrupted)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_over_a_ceiling_is_refused_naming_the_parameter_and_both_numbers() {
        let l = Limits {
            memory_bytes: GIB,
            seconds: 3600.0,
        };
        assert!(l.memory("plan", "--particles", 1e6).is_ok());
        let e = l
            .memory("plan", "--particles", 4e9 * 42.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--particles") && e.contains("156.5 GiB") && e.contains("1.0 GiB"),
            "{e}"
        );
        let e = l
            .time("plan", "--steps", f64::INFINITY)
            .unwrap_err()
            .to_string();
        assert!(e.contains("--steps") && e.contains("unbounded"), "{e}");
        assert!(l.time("plan", "--steps", 10.0).is_ok());
    }

    #[test]
    fn flags_out_of_range_are_refused() {
        assert!(Limits::new(Some(0.0), None).is_err());
        assert!(Limits::new(None, Some(f64::NAN)).is_err());
        let l = Limits::new(Some(2.0), Some(1.0)).unwrap();
        assert_eq!(l.memory_bytes, 2.0 * GIB);
        assert_eq!(l.seconds, 3600.0);
    }

    #[test]
    fn the_tree_ceiling_fits_half_the_memory() {
        let l = Limits {
            memory_bytes: GIB,
            seconds: 1.0,
        };
        let n = l.max_tree_sims(tree_bytes_per_sim(16));
        assert!((n as f64) * tree_bytes_per_sim(16) <= 0.5 * GIB + 2000.0);
        assert!(n > 100_000);
    }
}
