//! The points of a sweep: their parameters, files, runs and records.

use super::*;

/// The plan parameters of one point (`pedestrians` for CDAP); an error names a series whose
/// domain does not fit its settings.
pub fn point_params(
    def: &Fig4Def,
    s: &Series,
    (sims, pedestrians): At,
    trials: usize,
) -> Result<PlanParams> {
    let mut search = SearchParams::new(match def.budget {
        BudgetUnit::Sims => Budget::Sims(sims),
        BudgetUnit::Ms => Budget::Time(std::time::Duration::from_millis(sims)),
    });
    search.accuracy = def.accuracy;
    search.tree = s.tree;
    search.rollout = s.rollout;
    search.reuse = s.reuse;
    let (noise_base, noise_slope) = def.noise.unwrap_or((0.5, 0.1));
    let cdap = pedestrians.map(|pedestrians| CdapSpec {
        pedestrians,
        noise_base,
        noise_slope,
    });
    let domain = PlanDomain::from_parts(s.domain, s.size, cdap, None)?;
    s.search
        .apply(&mut search, def.ucb, s.planner, domain.objects())?;
    Ok(PlanParams {
        domain,
        baseline: None,
        gamma: def.gamma,
        planner: s.planner,
        steps: search.depth_limit(def.gamma),
        search,
        trials,
    })
}

/// Check a Figure 4 definition before any point runs (one line naming the bad field).
pub fn check_def(name: &str, def: &Fig4Def) -> Result<()> {
    check_name(name, &def.figure)?;
    let file = format!("analysis/{name}.json");
    if def.series.is_empty() || def.sims.is_empty() {
        return Err(Error::invalid(
            file,
            "needs at least one series and one budget",
        ));
    }
    let cdap = on_pedestrians(name);
    for s in &def.series {
        let ok = match s.domain {
            DomainName::Rocksample | DomainName::JointRocksample => !cdap && s.size.is_some(),
            DomainName::Cdap => cdap && s.size.is_none(),
            DomainName::Tiger | DomainName::Mos | DomainName::Pomdp | DomainName::Tabular => false,
        };
        if !ok {
            return Err(Error::invalid(
                file,
                format!(
                    "series '{}' does not belong here: allowed {}",
                    s.stem(),
                    if cdap {
                        "cdap series without a size"
                    } else {
                        "rocksample or joint-rocksample series with a size"
                    }
                ),
            ));
        }
    }
    if cdap == def.pedestrians.is_empty() {
        return Err(Error::invalid(
            file,
            "lists pedestrian counts if and only if it is the CDAP sweep",
        ));
    }
    Ok(())
}

/// Where a point is: simulations, and pedestrians for CDAP.
pub type At = (u64, Option<usize>);

/// A sweep's points in run order (cheapest first): `(series, (sims, pedestrians))`, each
/// series at the budgets up to its `max_budget`.
pub fn points(name: &str, def: &Fig4Def, quick: bool) -> Vec<(usize, At)> {
    let (budgets, peds) = if quick {
        (&def.quick.sims, &def.quick.pedestrians)
    } else {
        (&def.sims, &def.pedestrians)
    };
    let peds: Vec<Option<usize>> = if on_pedestrians(name) {
        peds.iter().map(|&n| Some(n)).collect()
    } else {
        vec![None]
    };
    let mut out = Vec::new();
    for &sims in budgets {
        for &n in &peds {
            out.extend(
                (def.series.iter().enumerate())
                    .filter(|(_, s)| s.max_budget.is_none_or(|m| sims <= m))
                    .map(|(i, _)| (i, (sims, n))),
            );
        }
    }
    out
}

/// Trials per point of series `s` at the scale in use: its own `trials` or the
/// definition's, and under `--quick` at most the quick scale's.
pub fn trials_of(def: &Fig4Def, s: &Series, quick: bool) -> usize {
    match (quick, s.trials) {
        (false, t) => t.unwrap_or(def.trials),
        (true, t) => t.map_or(def.quick.trials, |t| t.min(def.quick.trials)),
    }
}

/// The result file of one point: series stem, budget and, for CDAP, pedestrians.
pub fn point_file(def: &Fig4Def, s: &Series, (sims, peds): At) -> String {
    let unit = match def.budget {
        BudgetUnit::Sims => "",
        BudgetUnit::Ms => "ms",
    };
    match peds {
        Some(n) => format!("{}-{sims}{unit}-n{n}", s.stem()),
        None => format!("{}-{sims}{unit}", s.stem()),
    }
}

/// Run (or resume, or reuse) one point's plan record at `path`, of its run's `shard` (none:
/// the whole run): a finished record made from `params` and `seed` (and this shard) is kept,
/// an unfinished one resumed, one with fewer trials but otherwise the same grown (so raising a
/// definition's `trials` keeps the trials done), anything else rerun (always under `--force`).
/// `what` is said before a run unless quiet.
pub(crate) fn run_point(
    params: &PlanParams,
    seed: u64,
    path: &std::path::Path,
    ctx: &Context,
    shard: Option<crate::experiment::runner::Shard>,
    what: &str,
) -> Result<PathBuf> {
    let previous = if !ctx.force && path.exists() {
        plan::load_record(path)
            .ok()
            .filter(|r| r.params.grows_to(params) && r.header.seed == seed && r.shard == shard)
    } else {
        None
    };
    if (previous.as_ref()).is_none_or(|r| r.params != *params || !r.complete) {
        if !ctx.quiet {
            eprintln!("{what}");
        }
        plan::run(
            params,
            seed,
            &RunOptions {
                json: Some(path),
                resume: previous.as_ref(),
                shard,
                quiet: ctx.quiet,
            },
        )?;
    }
    Ok(path.to_path_buf())
}

/// A whole-run point record at `path` made from `params` and `seed`, if there is one.
pub(crate) fn load_point(
    path: &std::path::Path,
    params: &PlanParams,
    seed: u64,
) -> Result<Option<PlanRecord>> {
    if !path.exists() {
        return Ok(None);
    }
    // A record that cannot be read, or does not hold together, is an error naming it: a
    // figure never shows a damaged point as missing, nor a tampered summary as a result.
    let r = plan::load_record(path)?;
    Ok((r.params == *params && r.header.seed == seed && r.shard.is_none()).then_some(r))
}

/// Write a sweep's summary record `results/NAME.json` (atomically) and its markdown table
/// `results/NAME.md`.
pub(crate) fn write_summary<R: Serialize + serde::de::DeserializeOwned>(
    ctx: &Context,
    name: &str,
    record: &R,
    table: &str,
) -> Result<()> {
    write_json_atomic(&ctx.results().join(format!("{name}.json")), record)?;
    let path = ctx.results().join(format!("{name}.md"));
    crate::io::write::write_bytes(&path, table.as_bytes(), true)
}

/// The least-squares slope of `ln y` on `ln x` over the points with both positive: the
/// exponent `k` of `y ~ x^k` (`None` for fewer than two such points).
pub fn log_log_slope(points: &[(f64, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> = (points.iter())
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if logs.len() < 2 {
        return None;
    }
    let n = logs.len() as f64;
    let (mx, my) = logs
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let sxx: f64 = logs.iter().map(|(x, _)| (x - mx) * (x - mx)).sum();
    let sxy: f64 = logs.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Read a summary record of sweep `name`, checking its kind and schema version.
pub fn load_record(name: &str, path: &std::path::Path) -> Result<Fig4Record> {
    let header = crate::io::read_header(path)?;
    header.expect(path, name, SCHEMA_VERSION)?;
    read_json(path, &format!("a {name} record"))
}
