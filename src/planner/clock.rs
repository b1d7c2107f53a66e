//! The clock a time budget is counted on (`plan --clock wall|cpu`).
//!
//! - [`Clock::Wall`] (ours, the default): wall time from the start of the search, everything in
//!   it counted (the scenario draw, the root's bounds, the trials), and time the thread waits
//!   for a core counted too.
//! - [`Clock::Cpu`]: the searching thread's own CPU time (`CLOCK_THREAD_CPUTIME_ID`). DESPOT
//!   counts its trials and backups only, as the AdaCompNUS DESPOT's `clock()` spans do
//!   (`src/solver/despot.cpp`, the `used_time` of `ConstructTree`; its process has one
//!   thread, so its process CPU time is the search thread's); POMCP counts its whole search. A
//!   busy neighbour, another process or another worker, takes none of the budget.
//!
//! Results under a time budget depend on the machine either way; only a simulation or trial
//! budget is reproducible.

use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// What a time budget counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Clock {
    /// Wall time from the start of the search (ours).
    #[default]
    Wall,
    /// The search thread's CPU time (the reference DESPOT's spans).
    Cpu,
}

impl Clock {
    /// Serde's test for the default (records name the clock only when it is `cpu`).
    pub fn is_wall(&self) -> bool {
        *self == Clock::Wall
    }
}

/// The calling thread's CPU time so far.
pub fn thread_cpu() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_THREAD_CPUTIME_ID exists on Linux
    // and macOS. A failure leaves it zero, which reads as no time spent.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    Duration::new(
        ts.tv_sec.max(0) as u64,
        ts.tv_nsec.clamp(0, 999_999_999) as u32,
    )
}

/// The time a search has spent on its clock. Under [`Clock::Cpu`] only the spans between
/// [`Stopwatch::resume`] and [`Stopwatch::pause`] count (it starts running); under
/// [`Clock::Wall`] everything since [`Stopwatch::start`] does.
#[derive(Debug, Clone)]
pub struct Stopwatch {
    clock: Clock,
    wall: Instant,
    spent: Duration,
    since: Option<Duration>,
}

impl Stopwatch {
    /// A running stopwatch on `clock`.
    pub fn start(clock: Clock) -> Self {
        Self {
            clock,
            wall: Instant::now(),
            spent: Duration::ZERO,
            since: (clock == Clock::Cpu).then(thread_cpu),
        }
    }

    /// Stop counting CPU time (no effect on the wall clock).
    pub fn pause(&mut self) {
        if let Some(t) = self.since.take() {
            self.spent += thread_cpu().saturating_sub(t);
        }
    }

    /// Count CPU time again.
    pub fn resume(&mut self) {
        if self.clock == Clock::Cpu && self.since.is_none() {
            self.since = Some(thread_cpu());
        }
    }

    /// The time counted so far.
    pub fn elapsed(&self) -> Duration {
        match (self.clock, self.since) {
            (Clock::Wall, _) => self.wall.elapsed(),
            (Clock::Cpu, Some(t)) => self.spent + thread_cpu().saturating_sub(t),
            (Clock::Cpu, None) => self.spent,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Spin until this thread has used `d` more CPU time.
    fn spin(d: Duration) {
        let t = thread_cpu();
        let mut x = 0u64;
        while thread_cpu().saturating_sub(t) < d {
            x = std::hint::black_box(x.wrapping_add(1));
        }
    }

    /// A busy neighbour's CPU time is not this thread's: while a neighbour thread spins for
    /// 100 ms of CPU, this one waits for it and its CPU clock moves by almost nothing, where the
    /// process's clock (what `clock()` counts) moves by the neighbour's 100 ms.
    #[test]
    fn a_busy_neighbour_is_not_this_searchs_time() {
        let process = || {
            let mut ts = libc::timespec {
                tv_sec: 0,
                tv_nsec: 0,
            };
            unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
            Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
        };
        let w = Stopwatch::start(Clock::Cpu);
        let p0 = process();
        std::thread::spawn(|| spin(Duration::from_millis(100)))
            .join()
            .unwrap();
        assert!(process() - p0 >= Duration::from_millis(100));
        assert!(w.elapsed() < Duration::from_millis(20), "{:?}", w.elapsed());
    }

    /// A paused CPU stopwatch counts none of the work done meanwhile; a running one counts it.
    #[test]
    fn a_paused_cpu_stopwatch_counts_nothing() {
        let mut w = Stopwatch::start(Clock::Cpu);
        w.pause();
        spin(Duration::from_millis(40));
        assert!(w.elapsed() < Duration::from_millis(5), "{:?}", w.elapsed());
        w.resume();
        spin(Duration::from_millis(40));
        assert!(
            w.elapsed() >= Duration::from_millis(40),
            "{:?}",
            w.elapsed()
        );
    }
}
