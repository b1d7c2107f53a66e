//! The theory figures: the bound, its validation (with calibration) and the planner-error check.

use super::*;

/// The bound figure's definition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoundDef {
    /// Always `bound`.
    pub figure: String,
    /// What the figure shows.
    pub description: String,
    /// The estimate it takes `R_hat` from: Figure 2a's result with this supremum mode.
    pub supremum: String,
    /// Horizon of the rows drawn.
    pub horizon: usize,
    /// Smallest `n`.
    pub n_min: u64,
    /// Largest `n`.
    pub n_max: u64,
    /// Points on the log grid.
    pub points: usize,
    /// Failure probability.
    pub delta: f64,
    /// Target error marked on the curves.
    pub target_error: f64,
    /// Horizon for `--quick` (Figure 2a's quick horizons must include it).
    pub quick_horizon: usize,
}

/// The validation figure's definition: the run's parameters as the record states them (its
/// instance is instance 0 of `generation` at `seed`, so `instance_file` stays out), and what
/// the figure adds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ValidateDef {
    /// Always `validate`.
    pub figure: String,
    /// What the figure shows.
    pub description: String,
    /// The master seed (the instance is instance 0 of it).
    pub seed: u64,
    /// The run's parameters, at full scale.
    #[serde(flatten)]
    pub params: ValidateParams,
    /// Instance generation.
    pub generation: GenParams,
    /// `ns` for `--quick`.
    pub quick_ns: Vec<usize>,
    /// Trials for `--quick`.
    pub quick_trials: usize,
}

/// The planner-error figure's definition: the run's parameters as the record states them, and
/// what the figure adds (the seed, the instance generation, the quick scale).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlannerErrorDef {
    /// The figure's name: `planner-error` or `planner-error-fv`.
    pub figure: String,
    /// What the figure shows.
    pub description: String,
    /// The master seed (the instance is instance 0 of it).
    pub seed: u64,
    /// The run's parameters, at full scale.
    #[serde(flatten)]
    pub params: PlannerErrorParams,
    /// Instance generation.
    pub generation: GenParams,
    /// `ns` for `--quick`.
    pub quick_ns: Vec<usize>,
    /// Trials for `--quick`.
    pub quick_trials: usize,
}

/// Compute (or reuse) the record of planner-error figure `name` (`planner-error`, or
/// `planner-error-fv` with FV-POMCP's lines), `results/NAME.json`.
pub fn planner_error_record(ctx: &Context, name: &str) -> Result<PlannerErrorRecord> {
    let def: PlannerErrorDef = ctx.definition(name)?;
    check_name(name, &def.figure)?;
    let mut params = def.params.clone();
    if ctx.quick {
        params.ns.clone_from(&def.quick_ns);
        params.trials = def.quick_trials;
    }
    let inst = DomainSpec::Toy(generate_instances(&def.generation, 1, def.seed)?.remove(0));
    let path = ctx.results().join(format!("{name}.json"));
    if !ctx.force && path.exists() {
        if let Ok(r) = read_json::<PlannerErrorRecord>(&path, "a planner-error record") {
            // A record of an older schema lacks what the code now computes (4: the optimal
            // gap's `optimal_error`), even where reading it back fills the gap with nothing.
            let same = r.params == params
                && r.header.seed == def.seed
                && r.instance == inst
                && r.header.schema_version == planner_error::SCHEMA_VERSION;
            if same && crate::io::is_current(&path, &r) {
                return Ok(r);
            }
        }
    }
    let rec = planner_error::run(&params, &inst, def.seed)?;
    write_json_atomic(&path, &rec)?;
    Ok(rec)
}

/// Compute the bound record from Figure 2a's result.
pub fn bound_record(ctx: &Context) -> Result<BoundRecord> {
    let def: BoundDef = ctx.definition("bound")?;
    check_name("bound", &def.figure)?;

    if def.n_min == 0 || def.n_max <= def.n_min || def.points < 2 {
        return Err(Error::invalid(
            "analysis/bound.json",
            "needs 1 <= n_min < n_max and points >= 2",
        ));
    }
    // n is drawn on a log axis and computed in f64: beyond 2^53 neither is exact.
    if def.n_max > 9_000_000_000_000_000 {
        return Err(Error::range(
            "n_max in analysis/bound.json",
            def.n_max,
            "n_min < n_max <= 9e15 (exact integers in f64)",
        ));
    }
    crate::limits::Limits::current().memory(
        "the bound figure",
        "points in analysis/bound.json",
        def.points as f64 * 4096.0,
    )?;
    let (sampled, exact) = fig2a_records(ctx)?;
    let source = match def.supremum.as_str() {
        "exact" => exact,
        "sampled" => sampled,
        other => {
            return Err(Error::range(
                "supremum in analysis/bound.json",
                other,
                "\"exact\" or \"sampled\"",
            ))
        }
    };
    let (a, b) = ((def.n_min as f64).ln(), (def.n_max as f64).ln());
    let mut ns: Vec<u64> = (0..def.points)
        .map(|i| {
            (a + (b - a) * i as f64 / (def.points - 1) as f64)
                .exp()
                .round() as u64
        })
        .collect();
    ns.dedup();
    let params = BoundParams {
        ns,
        delta: def.delta,
        target_error: Some(def.target_error),
        horizon: Some(if ctx.quick {
            def.quick_horizon
        } else {
            def.horizon
        }),
        count_agent_cell: false,
        from: Some(format!("fig2a-{}.json", def.supremum)),
        numbers: None,
    };
    let rows = from_estimate(&source, &params)?;
    let record = BoundRecord::new(params, rows, source.header.seed);
    write_json_atomic(&ctx.results().join("bound.json"), &record)?;
    Ok(record)
}

/// The units of the validation sweep at the scale in use: factorisations x n.
pub fn validate_units(ctx: &Context) -> Result<usize> {
    let def: ValidateDef = ctx.definition("validate")?;
    check_name("validate", &def.figure)?;
    let ns = if ctx.quick {
        &def.quick_ns
    } else {
        &def.params.ns
    };
    Ok(def.params.partitions.len() * ns.len())
}

/// Compute (or reuse, or resume) the validation record.
pub fn validate_record(ctx: &Context) -> Result<ValidateRecord> {
    let def: ValidateDef = ctx.definition("validate")?;
    check_name("validate", &def.figure)?;
    if let Some(f) = &def.params.instance_file {
        return Err(Error::invalid(
            "instance_file in analysis/validate.json",
            format!(
                "'{f}' is not used: the figure runs on instance 0 of its generation; leave it out"
            ),
        ));
    }
    let mut params = def.params.clone();
    if ctx.quick {
        params.ns.clone_from(&def.quick_ns);
        params.trials = def.quick_trials;
    }
    let inst = DomainSpec::Toy(generate_instances(&def.generation, 1, def.seed)?.remove(0));
    let path = ctx.sweep_result("validate");
    let prev = if path.exists() {
        validate::load_record(&path).ok()
    } else {
        None
    };
    let same = prev.filter(|r| {
        r.params == params
            && r.header.seed == def.seed
            && r.instance == inst
            && crate::io::is_current(&path, r)
    });
    if let Some(r) = same.as_ref().filter(|r| r.complete && !ctx.force) {
        return Ok(r.clone());
    }
    let resume = same.filter(|_| !ctx.force);
    validate::run(
        &params,
        &inst,
        def.seed,
        &runner::RunOptions {
            json: Some(&path),
            resume: resume.as_ref(),
            shard: ctx.shard,
            quiet: ctx.quiet,
        },
    )
}

/// The validation figure at `stem`, and beside it the calibration figure (exceedance of
/// `c x bound` against `c`) at `stem` + `-calibration`.
pub(crate) fn draw_validate(rec: &ValidateRecord, stem: &Path) -> Result<(PathBuf, PathBuf)> {
    let mut cal = stem.as_os_str().to_owned();
    cal.push("-calibration");
    render(
        &crate::plot::CalibrationFigure { record: rec },
        Path::new(&cal),
    )?;
    render(&ValidateFigure { record: rec }, stem)
}
