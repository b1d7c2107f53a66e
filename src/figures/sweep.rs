//! The long sweeps of plan runs (Figure 4, its MOS, CDAP and equal-time panels, the scaling
//! studies and the UCB scans) as figures: run point by point, sharded over a job array, merged
//! back, and drawn from the point records.
//!
//! A sweep's units are its points' trials, numbered across the points in the sweep's order:
//! point `p`'s trial `t` is unit `O_p + t`, where `O_p` counts the trials of the points before
//! it, and `--shard I/N` runs the units `u` with `u mod N = I`. So every shard holds about
//! `1/N` of every point's trials, and the shards are balanced by cost whatever the points cost,
//! even where `N` exceeds a point's trials or the number of points. On disk, a point with at
//! least `N` trials is run as its own shard `(I - O_p) mod N` of `N`; a point with `T < N`
//! trials as shard `t` of `T`, one trial each. Either way each shard file is a plan record of
//! that point's run, and [`merge_shards`] joins each point's files into the record the
//! unsharded run writes.

use super::{Context, Drawn};
use crate::error::{Error, Result};
use crate::experiment::merge::merge_files;
use crate::experiment::plan::{self, PlanParams};
use crate::experiment::runner::Shard;
use crate::experiment::sweep::fig4::run_point;
use std::path::PathBuf;

/// One point of a sweep: its plan run, its record's path without the `.json`, and what a
/// progress line calls it.
#[derive(Debug, Clone)]
pub struct SweepPoint {
    /// The run.
    pub params: PlanParams,
    /// `results/NAME/STEM`: the record is `STEM.json`, a shard's `STEM.shard-I-of-N.json`.
    pub stem: PathBuf,
    /// A line naming it.
    pub what: String,
}

impl SweepPoint {
    fn file(&self, shard: Option<Shard>) -> PathBuf {
        let name = self
            .stem
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let file = match shard {
            Some(s) => format!("{name}.shard-{}-of-{}.json", s.index, s.count),
            None => format!("{name}.json"),
        };
        self.stem.with_file_name(file)
    }
}

/// The shard of a point's own run that sweep shard `s` runs (module docs), for a point whose
/// trials start at unit `offset` and number `trials`; `None` when it runs none of them.
pub fn point_shard(s: Shard, offset: usize, trials: usize) -> Option<Shard> {
    let j = (s.index + s.count - offset % s.count) % s.count;
    if trials >= s.count {
        Shard::new(j, s.count).ok()
    } else {
        (j < trials).then(|| Shard::new(j, trials).ok()).flatten()
    }
}

/// The shards of a point's run that `N` sweep shards write: `N` of them, or one per trial
/// where it has fewer than `N`.
fn point_count(n: usize, trials: usize) -> usize {
    if trials >= n {
        n
    } else {
        trials
    }
}

/// Each point with the shard of its run that `s` runs (module docs).
fn shard_points(points: &[SweepPoint], s: Shard) -> Vec<(&SweepPoint, Shard)> {
    let mut offset = 0;
    let mut out = Vec::new();
    for p in points {
        if let Some(sh) = point_shard(s, offset, p.params.trials) {
            out.push((p, sh));
        }
        offset += p.params.trials;
    }
    out
}

/// Run (or resume, or reuse) a sweep's points in order, redrawing the figure with `redraw`
/// after each; returns the figure's files. Under `--shard` it runs only the shard's units and
/// returns the shard records written (drawing nothing).
pub fn run_sweep(
    name: &str,
    ctx: &Context,
    seed: u64,
    points: &[SweepPoint],
    redraw: fn(&str, &Context) -> Result<Drawn>,
) -> Result<Vec<PathBuf>> {
    if let Some(s) = ctx.shard {
        let mine = shard_points(points, s);
        if mine.is_empty() {
            return Err(Error::range(
                "--shard",
                s,
                format!(
                    "a shard that holds a unit: {name} has {} trials in all, so I < N <= {}",
                    total_trials(points),
                    total_trials(points)
                ),
            ));
        }
        let mut written = Vec::new();
        for (p, sh) in mine {
            let file = p.file(Some(sh));
            run_point(&p.params, seed, &file, ctx, Some(sh), &p.what)?;
            written.push(file);
        }
        return Ok(written);
    }
    for p in points {
        run_point(&p.params, seed, &p.file(None), ctx, None, &p.what)?;
        redraw(name, ctx)?;
    }
    let (png, svg) = redraw(name, ctx)?;
    Ok(vec![png, svg])
}

fn total_trials(points: &[SweepPoint]) -> usize {
    points.iter().map(|p| p.params.trials).sum()
}

/// Join the shard records that `figure NAME --shard I/N` wrote for `I = 0..N-1` into every
/// point's record, beside them. A point's missing shard, or one of another run, is refused in
/// one line naming it, before anything is written.
pub fn merge_shards(points: &[SweepPoint], n: usize) -> Result<Vec<PathBuf>> {
    let mut plan = Vec::new();
    for p in points {
        let count = point_count(n, p.params.trials);
        let files: Vec<PathBuf> = (0..count)
            .map(|i| p.file(Shard::new(i, count).ok()))
            .collect();
        if let Some(missing) = files.iter().find(|f| !f.exists()) {
            return Err(Error::invalid(
                format!("merge of {}", p.what),
                format!(
                    "{} is missing: every shard 0..{n} must have run (resubmit the shards that did not finish)",
                    missing.display()
                ),
            ));
        }
        plan.push((files, p.file(None)));
    }
    // Every point's shards read and checked before the first write.
    for (files, _) in &plan {
        for f in files {
            plan::load_record(f)?;
        }
    }
    let mut written = Vec::new();
    for (files, out) in plan {
        merge_files(&files, &out)?;
        written.push(out);
    }
    Ok(written)
}

/// One line per point that shard `s` runs, and a total: its trials, and their cost in one
/// core's seconds, measured where a record of the point holds trials, else modelled.
pub fn shard_plan(points: &[SweepPoint], s: Shard, seed: u64) -> Result<Vec<String>> {
    let mut lines = Vec::new();
    let (mut trials, mut seconds, mut measured) = (0usize, 0.0, 0usize);
    let mine = shard_points(points, s);
    for (p, sh) in &mine {
        let held = (0..p.params.trials).filter(|&t| sh.holds(t)).count();
        let (per, how) = match recorded_trial_seconds(p) {
            Some(x) => {
                measured += 1;
                (x, "recorded")
            }
            None => (modelled_trial_seconds(&p.params, seed)?, "modelled"),
        };
        trials += held;
        seconds += per * held as f64;
        lines.push(format!(
            "  {}: {held} of {} trials (its shard {sh}), {:.3} s a trial ({how})",
            p.what, p.params.trials, per
        ));
    }
    lines.insert(
        0,
        format!(
            "shard {s}: {trials} trials of {} points, about {:.2} core-hours ({measured} points' cost recorded, {} modelled)",
            mine.len(),
            seconds / 3600.0,
            mine.len() - measured
        ),
    );
    Ok(lines)
}

/// A trial's mean cost in a record of the point, whole or a shard: steps times the planning
/// and update seconds a step.
fn recorded_trial_seconds(p: &SweepPoint) -> Option<f64> {
    let dir = p.stem.parent()?;
    let stem = p.stem.file_name()?.to_string_lossy().into_owned();
    let mut files = vec![p.file(None)];
    files.extend(
        std::fs::read_dir(dir)
            .ok()?
            .flatten()
            .map(|e| e.path())
            .filter(|f| {
                f.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with(&format!("{stem}.shard-")))
            }),
    );
    files.iter().find_map(|f| {
        let rec = plan::load_record(f).ok()?;
        let n = rec.trials.len();
        (n > 0 && rec.params == p.params).then(|| {
            rec.trials
                .iter()
                .map(|t| t.steps as f64 * t.seconds_per_step + t.update_seconds)
                .sum::<f64>()
                / n as f64
        })
    })
}

/// A trial's cost by the plan run's cost model (`crate::limits`), on the reference machine.
fn modelled_trial_seconds(params: &PlanParams, seed: u64) -> Result<f64> {
    plan::PlanRun::new(params, seed).map(|r| r.trial_seconds())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The brute-force oracle of the unit numbering: over several sweeps of points with
    /// various trial counts, sweep shard `s` runs exactly the units `u = O_p + t` with
    /// `u mod N = s`, each once, and the point shards it names hold exactly those trials.
    #[test]
    fn each_unit_runs_in_exactly_the_shard_of_its_number() {
        for trials in [vec![4usize; 5], vec![1, 7, 2, 100, 3], vec![25; 6], vec![2]] {
            for n in 1..=9 {
                let mut seen = vec![0usize; trials.iter().sum()];
                for i in 0..n {
                    let s = Shard::new(i, n).unwrap();
                    let mut offset = 0;
                    for &t in &trials {
                        if let Some(sh) = point_shard(s, offset, t) {
                            assert_eq!(sh.count, point_count(n, t));
                            for k in (0..t).filter(|&k| sh.holds(k)) {
                                assert_eq!((offset + k) % n, i, "unit {} in shard {s}", offset + k);
                                seen[offset + k] += 1;
                            }
                        }
                        offset += t;
                    }
                }
                assert!(
                    seen.iter().all(|&c| c == 1),
                    "{trials:?} over {n}: {seen:?}"
                );
            }
        }
    }
}
