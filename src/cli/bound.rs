//! `rademacher bound`: Theorem 1 for an estimate record or for given numbers.

use super::args::{count, number};
use crate::experiment::bound::{
    from_estimate, from_numbers, BoundParams, BoundRecord, Numbers, VariantAt,
};
use crate::experiment::estimate::load_record;
use crate::io::write_json_atomic;
use crate::model::partition::Partition;
use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;

/// Arguments of `rademacher bound`.
#[derive(Debug, Args)]
pub struct BoundArgs {
    /// An `estimate` JSON record to take R_hat, R_max, |A|, K and the factor ranges from.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["r_hat", "r_max", "gamma", "actions", "k_states", "partition", "locations"])]
    pub from: Option<PathBuf>,
    /// Take R_hat from a --from record that is a shard or an unfinished run (labelled partial
    /// in the output); without it such a record is refused.
    #[arg(long, requires = "from")]
    pub allow_partial: bool,
    /// R_hat (the max over factors and actions; each factor's, for the per-factor form).
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub r_hat: Option<f64>,
    /// The samples R_hat was measured on: a row at that n is the bound Theorem 1 states there;
    /// every other row (and every row without this flag) is labelled a plug-in estimate.
    #[arg(long, value_parser = count, allow_negative_numbers = true, requires = "r_hat")]
    pub r_hat_samples: Option<usize>,
    /// R_max, the reward range (each factor's, for the per-factor form).
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub r_max: Option<f64>,
    /// Discount gamma in [0, 1).
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub gamma: Option<f64>,
    /// Number of actions |A|.
    #[arg(long, value_parser = count, allow_negative_numbers = true)]
    pub actions: Option<usize>,
    /// K = sum_i |S_i|.
    #[arg(long, value_parser = number, allow_negative_numbers = true, conflicts_with = "partition")]
    pub k_states: Option<f64>,
    /// A partition such as 0,1/2/3: gives |C| and, with --locations, K = sum_i L^|G_i|.
    #[arg(long, value_name = "GROUPS", requires = "locations")]
    pub partition: Option<String>,
    /// Cells L, for K from --partition.
    #[arg(long, value_parser = count, allow_negative_numbers = true)]
    pub locations: Option<usize>,
    /// Sample sizes n.
    #[arg(long = "n", value_parser = count, value_delimiter = ',', default_value = "1000", allow_negative_numbers = true)]
    pub ns: Vec<usize>,
    /// Failure probability delta, in (0, 1).
    #[arg(long, default_value_t = 0.05, value_parser = number, allow_negative_numbers = true)]
    pub delta: f64,
    /// Horizon H: the finite-horizon range (with --from, only rows of this horizon).
    #[arg(long, value_parser = count, allow_negative_numbers = true)]
    pub horizon: Option<usize>,
    /// Invert the bound: the smallest n reaching this error.
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub target_error: Option<f64>,
    /// Count the known agent cell in K.
    #[arg(long)]
    pub count_agent_cell: bool,
    /// Write the JSON record to FILE (`-` for stdout).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// The joint-class forms, valid for M_C's own trees: draw n samples of M_C per root action
    /// from the toy instance, measure the same-sample R_hat (exact supremum) and the class
    /// envelope, and bound (with --factors, --horizon [default 2], --seed, --instance).
    /// With --target-error, the smallest n of a grid (--n, or 10, 20, 40, ..., 10240 when
    /// --n is not given) at which each form reaches the target, delta split over the grid.
    #[arg(long, conflicts_with_all = ["from", "r_hat", "r_max", "gamma", "actions", "k_states"])]
    pub joint: bool,
    /// With --joint: factor counts |C| (canonical partitions) [default: 1,2,3,4].
    #[arg(long, value_parser = count, value_delimiter = ',', allow_negative_numbers = true, requires = "joint")]
    pub factors: Option<Vec<usize>>,
    /// With --joint: Monte Carlo sign draws of the same-sample R_hat.
    #[arg(long, default_value_t = 200, value_parser = count, allow_negative_numbers = true)]
    pub sigma_draws: usize,
    /// With --joint: master seed (the instance is instance 0 of it unless --instance).
    #[arg(long, default_value_t = 1, value_parser = super::args::seed)]
    pub seed: u64,
    /// With --joint: an instance file written by `rademacher instance`.
    #[arg(long, value_name = "FILE", requires = "joint")]
    pub instance: Option<PathBuf>,
    /// With --joint: take the samples of M_C from FILE (a `joint-samples` file, as
    /// `validate --export-samples` writes) instead of drawing them; the file gives the
    /// partitions, n, horizon and the sign seed, and its samples are checked against the
    /// model asked (--domain, --instance).
    #[arg(long, value_name = "FILE", requires = "joint", conflicts_with_all = ["factors", "ns", "horizon", "target_error"])]
    pub samples: Option<PathBuf>,
    /// With --joint: the domain.
    #[command(flatten)]
    pub domain: super::args::DomainArgs,
}

/// Run `rademacher bound`.
pub fn run(a: BoundArgs) -> Result<()> {
    if a.ns.contains(&0) {
        bail!("--n = 0 is out of range: allowed whole numbers >= 1 (samples)");
    }
    if let Some(p) = &a.json {
        crate::io::check_output(p)?;
    }
    if a.joint {
        return run_joint(&a);
    }
    let mut params = BoundParams {
        ns: a.ns.iter().map(|&n| n as u64).collect(),
        delta: a.delta,
        target_error: a.target_error,
        horizon: a.horizon,
        count_agent_cell: a.count_agent_cell,
        from: a.from.as_ref().map(|p| p.display().to_string()),
        numbers: None,
    };
    let (rows, seed) = match &a.from {
        Some(path) => {
            let rec = load_record(path)?;
            let exp = crate::experiment::estimate::EstimateRun::of_record(&rec)?;
            let what = format!("--from {}", path.display());
            let cov = crate::experiment::runner::check_input(&exp, &rec, &what, a.allow_partial)?;
            if let Some(label) = cov.partial_label() {
                eprintln!("note: {what} is {label}; the bounds use only those units");
                params.from = Some(format!("{} ({label})", path.display()));
            }
            (from_estimate(&rec, &params)?, rec.header.seed)
        }
        None => {
            let missing: Vec<&str> = [
                ("--r-hat", a.r_hat.is_none()),
                ("--r-max", a.r_max.is_none()),
                ("--gamma", a.gamma.is_none()),
                ("--actions", a.actions.is_none()),
                (
                    "--k-states or --partition with --locations",
                    a.k_states.is_none() && a.partition.is_none(),
                ),
            ]
            .iter()
            .filter(|x| x.1)
            .map(|x| x.0)
            .collect();
            if !missing.is_empty() {
                bail!("without --from, give {}", missing.join(", "));
            }
            let partition = a
                .partition
                .as_deref()
                .map(Partition::parse_any)
                .transpose()?;
            let cell = |l: usize| if a.count_agent_cell { l as f64 } else { 1.0 };
            let k_states = match (&partition, a.k_states, a.locations) {
                (Some(p), _, Some(l)) => {
                    if l == 0 {
                        bail!("--locations = 0 is out of range: allowed a whole number >= 1");
                    }
                    p.groups()
                        .iter()
                        .map(|g| (l as f64).powi(g.len() as i32) * cell(l))
                        .sum()
                }
                (None, Some(k), _) => k,
                _ => bail!("give --k-states, or --partition with --locations"),
            };
            let x = Numbers {
                r_hat: a.r_hat.unwrap_or_default(),
                r_max: a.r_max.unwrap_or_default(),
                gamma: a.gamma.unwrap_or_default(),
                actions: a.actions.unwrap_or_default(),
                k_states,
                partition,
                r_hat_samples: a.r_hat_samples,
            };
            let rows = from_numbers(&x, &params)?;
            params.numbers = Some(x);
            (rows, 0)
        }
    };
    let record = BoundRecord::new(params, rows, seed);
    match a.json.as_deref() {
        Some(p) if p.as_os_str() == "-" => crate::io::print_json(&record)?,
        other => {
            print_table(&record)?;
            if let Some(p) = other {
                write_json_atomic(p, &record)?;
                eprintln!("wrote {}", p.display());
            }
        }
    }
    Ok(())
}

fn cell(v: &Option<VariantAt>, target: bool) -> String {
    match v {
        None => format!("{:>31}", "-"),
        Some(v) => {
            let n = if !target {
                String::new()
            } else {
                match v.n_for_target {
                    Some(n) => format!(" n*={n}"),
                    None => " n*=never".into(),
                }
            };
            format!(
                "{:>9.3} {:>9.3} {:>9.3}{n}",
                v.terms.complexity, v.terms.range, v.terms.total
            )
        }
    }
}

fn print_table(r: &BoundRecord) -> std::io::Result<()> {
    let target = r.params.target_error.is_some();
    out!(
        "Theorem 1, delta = {}{}: each variant as complexity + range = total{}",
        r.params.delta,
        if r.params.count_agent_cell {
            ", K counts the agent cell"
        } else {
            ""
        },
        match r.params.target_error {
            Some(e) => format!("; n* = smallest n with bound <= {e}"),
            None => String::new(),
        }
    );
    out!("None of these three forms is a proof for M_C's own trees (docs/src/paper.md, \"Theorem 1\"); at |C| = 1 Eq. (7) and the per-factor form are, apart from R_hat's Monte Carlo error, which they do not budget. For forms that are proofs, use --joint.");
    let (rows, plug) = (r.rows.len(), r.rows.iter().filter(|x| x.plug_in).count());
    if plug > 0 {
        let k = r.rows.iter().find_map(|x| x.r_hat_samples);
        out!(
            "plug-in: {plug} of {rows} rows (marked *) use an R_hat measured on {} samples, not on the row's n: they estimate the bound at n, they are not it",
            k.map_or("an unstated number of".into(), |k| k.to_string())
        );
    }
    if r.rows.iter().any(|x| x.instances > 1) {
        out!("each cell is the largest over the instances, so it holds for each instance at delta (never their average)");
    }
    out!(
        "{:>3} {:<9} {:>2} {:>8} {:>9} | {:^31} | {:^31} | {:^31}",
        "|C|",
        "partition",
        "H",
        "n",
        "K",
        "Eq. (7) verbatim: not valid",
        "Eq. (7), H-range: not valid",
        "per-factor: not valid"
    );
    for row in &r.rows {
        out!(
            "{:>3} {:<9} {:>2} {:>8} {:>9} | {} | {} | {}",
            row.factors.map_or("-".into(), |f| f.to_string()),
            row.partition.as_ref().map_or("-".into(), |p| p.to_string()),
            row.horizon.map_or("-".into(), |h| h.to_string()),
            format!("{}{}", row.n, if row.plug_in { "*" } else { "" }),
            format!("{:.0}", row.k_states),
            cell(&Some(row.paper), target),
            cell(&row.paper_finite, target),
            cell(&row.per_factor, target),
        );
    }
    Ok(())
}

/// `rademacher bound --joint`.
fn run_joint(a: &BoundArgs) -> Result<()> {
    use crate::experiment::bound::{joint_record, JointParams};
    if a.sigma_draws < 2 {
        bail!(
            "--sigma-draws = {} is out of range: allowed at least 2",
            a.sigma_draws
        );
    }
    if let Some(path) = &a.samples {
        return run_joint_from_samples(a, path);
    }
    if let Some(e) = a.target_error.filter(|e| !(e.is_finite() && *e > 0.0)) {
        bail!("--target-error = {e} is out of range: allowed a finite number > 0");
    }
    let horizon = a.horizon.unwrap_or(2);
    if horizon > 4 {
        bail!("--horizon = {horizon} is out of range: allowed 0..=4 with --joint");
    }
    let inst = asked_instance(a)?;
    let objects = inst.num_objects()?;
    let partitions: Vec<Partition> = match (&a.partition, &a.factors) {
        (Some(p), _) => vec![Partition::parse(p, objects)?],
        (None, Some(f)) => f
            .iter()
            .map(|&m| Partition::canonical(objects, m))
            .collect::<crate::Result<_>>()?,
        (None, None) => (1..=objects)
            .map(|m| Partition::canonical(objects, m))
            .collect::<crate::Result<_>>()?,
    };
    // An inversion searches a grid of n: each is its own statement, so delta is split over
    // the grid (calculator::JointInversion).
    let ns = match a.target_error {
        Some(_) if a.ns == [1000] => (0..11).map(|k| 10usize << k).collect(),
        _ => a.ns.clone(),
    };
    let params = JointParams {
        ns,
        delta: a.delta,
        horizon,
        sigma_draws: a.sigma_draws,
        instance_file: a.instance.as_ref().map(|p| p.display().to_string()),
        rows_delta: None,
    };
    let record = joint_record(
        &inst,
        &partitions,
        params,
        a.target_error,
        a.seed,
        crate::experiment::estimate::DEFAULT_MAX_NODES,
    )?;
    print_joint(a, &record)
}

/// The one instance `--domain`, `--instance` and `--seed` name.
fn asked_instance(a: &BoundArgs) -> Result<crate::domains::spec::DomainSpec> {
    let model = super::args::ModelArgs::from_instance(a.instance.clone());
    let (specs, _, _) = a.domain.resolve(&model, Some(1), 1, a.seed)?;
    Ok(specs.into_iter().next().expect("one instance"))
}

/// `rademacher bound --joint --samples FILE`.
fn run_joint_from_samples(a: &BoundArgs, path: &std::path::Path) -> Result<()> {
    use crate::experiment::bound::{JointParams, JointRecord};
    use crate::experiment::samples;
    let file = samples::load(path)?;
    let inst = asked_instance(a)?;
    let what = format!("--samples {}", path.display());
    if file.instance != inst {
        bail!("{what} holds samples of another model than the one asked (its instance differs from the --domain/--instance given; the file names its own in \"instance\")");
    }
    if file.horizon > 4 {
        bail!(
            "{what}: horizon = {} is out of range: allowed 0..=4 with --joint",
            file.horizon
        );
    }
    let rows = crate::with_domain!(&inst, |d| samples::joint_rows_from(
        &d,
        &file,
        &what,
        a.sigma_draws,
        a.delta,
        crate::experiment::estimate::DEFAULT_MAX_NODES,
    ))?;
    let params = JointParams {
        ns: rows.iter().map(|r| r.n).collect(),
        delta: a.delta,
        horizon: file.horizon,
        sigma_draws: a.sigma_draws,
        instance_file: a.instance.as_ref().map(|p| p.display().to_string()),
        rows_delta: None,
    };
    let record = JointRecord::new(params, inst, rows, None, file.header.seed)?;
    print_joint(a, &record)
}

/// The joint record to stdout (`--json -`) or as a table, and to `--json FILE`.
fn print_joint(a: &BoundArgs, record: &crate::experiment::bound::JointRecord) -> Result<()> {
    let horizon = record.params.horizon;
    let seed = record.header.seed;
    let rows = &record.rows;
    match a.json.as_deref() {
        Some(p) if p.as_os_str() == "-" => crate::io::print_json(record)?,
        other => {
            out!(
                "Theorem 1 for M_C's own trees (valid), H = {horizon}, delta = {}, seed {seed}: complexity + range = total, the max over root actions; same-sample R_hat from n samples, {} sign draws",
                a.delta, a.sigma_draws
            );
            out!(
                "{:>3} {:<9} {:>7}  {:>9} {:>9} | {:^31} | {:^31} | {:^31}",
                "|C|",
                "partition",
                "n",
                "R_hat",
                "range B",
                "joint, worst range",
                "joint, class range",
                "joint, Bernstein"
            );
            for row in rows {
                let r_hat = row
                    .per_action
                    .iter()
                    .map(|(e, r)| r.centred((e.lo + e.hi) / 2.0))
                    .fold(f64::NEG_INFINITY, f64::max);
                let range = row
                    .per_action
                    .iter()
                    .map(|(e, _)| e.range())
                    .fold(0.0, f64::max);
                let cells: Vec<String> = row
                    .forms
                    .iter()
                    .map(|(_, t)| {
                        format!("{:>9.3} {:>9.3} {:>9.3}", t.complexity, t.range, t.total)
                    })
                    .collect();
                out!(
                    "{:>3} {:<9} {:>7}  {:>9.4} {:>9.3} | {} | {} | {}",
                    row.factors,
                    row.partition.to_string(),
                    row.n,
                    r_hat,
                    range,
                    cells[0],
                    cells[1],
                    cells[2]
                );
            }
            let at = record.params.rows_delta.unwrap_or(a.delta);
            if let Some(d) = record.params.rows_delta {
                out!("(every row above at delta / {} = {d:.5}: the inversion below searches {} values of n, a union bound over them)", record.params.ns.len(), record.params.ns.len());
            }
            out!(
                "The smallest of the three, as one statement at {} (a union bound over the forms: each at {:.5}; each form alone above holds at {at:.5}):",
                if record.params.rows_delta.is_some() { "delta over the grid".to_string() } else { format!("delta = {}", a.delta) },
                at / 3.0
            );
            for row in rows {
                let t = &row.tightest;
                out!(
                    "{:>3} {:<9} {:>7}  {:.3} ({} at delta/3)",
                    row.factors,
                    row.partition.to_string(),
                    row.n,
                    t.terms.total,
                    t.form.label()
                );
            }
            if let Some(sim) = &record.simultaneous {
                out!(
                    "All {} rows as one statement at delta = {} (a union bound over the rows' |C| and n and the three forms: each at delta/{} = {:.3e}):",
                    sim.statements,
                    sim.delta,
                    3 * sim.statements,
                    sim.delta_each
                );
                for (p, n, t) in &sim.rows {
                    out!(
                        "{:>3} {:<9} {:>7}  {:.3} ({})",
                        p.len(),
                        p.to_string(),
                        n,
                        t.terms.total,
                        t.form.label()
                    );
                }
            }
            if let Some(inv) = &record.inversion {
                out!(
                    "Smallest n of the grid {:?} with bound <= {} (each n at delta/{} = {:.5}; 'never': none in the grid):",
                    inv.grid, inv.target_error, inv.grid.len(), inv.delta_each
                );
                let show = |n: Option<usize>| n.map_or("never".to_string(), |n| n.to_string());
                for r in &inv.smallest {
                    let forms: Vec<String> = r
                        .forms
                        .iter()
                        .map(|(f, n)| format!("{} {}", f.label(), show(*n)))
                        .collect();
                    out!(
                        "{:>3} {:<9}  {}; smallest of the three {}",
                        r.partition.len(),
                        r.partition.to_string(),
                        forms.join(", "),
                        show(r.tightest)
                    );
                }
            }
            if let Some(p) = other {
                write_json_atomic(p, record)?;
                eprintln!("wrote {}", p.display());
            }
        }
    }
    Ok(())
}
