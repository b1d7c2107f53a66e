//! # Bring your own model: light bulbs
//!
//! A domain that is not in the crate, stated once through [`ObjectDomain`]; the crate derives
//! its factorisations `M_C`, their product and the joint model, and runs the analysis and the
//! planners on it ([`ObjectHints`] gives the planners no hints here). `n` bulbs (the objects) are each working (0) or broken (1); a working bulb
//! breaks with probability 0.1 per step. `inspect(j)` costs 1 (a shared cost, split evenly over
//! the factors) and reads bulb `j` correctly with probability 0.8; `replace(j)` earns 10 if bulb
//! `j` was broken and -5 if it was working, and leaves it working. An inspection of a bulb
//! outside a factor gives that factor no reading.
//!
//! ```sh
//! cargo run --release --example light_bulbs
//! ```

use rademacher::prelude::*;
use std::sync::Arc;

/// The light-bulb domain.
pub struct Bulbs {
    /// Number of bulbs.
    pub n: usize,
}

/// Readings: 0 none, 1 "looks working", 2 "looks broken".
const NONE: u8 = 0;

impl Bulbs {
    /// `Some(j)` for `inspect(j)` (actions `0..n`), `None` for `replace(j)` (actions `n..2n`).
    fn inspected(&self, a: ActionId) -> Option<usize> {
        (a < self.n).then_some(a)
    }
}

impl ObjectDomain for Bulbs {
    type Known = ();
    type Obs = u8;

    fn num_objects(&self) -> usize {
        self.n
    }
    fn object_domain(&self, _j: usize) -> usize {
        2
    }
    fn num_actions(&self) -> usize {
        2 * self.n
    }
    fn discount(&self) -> f64 {
        0.95
    }
    fn initial_known(&self) {}
    fn object_prior(&self, _j: usize) -> Vec<f64> {
        vec![0.7, 0.3]
    }
    fn known_step(&self, _k: &(), _a: ActionId) {}
    fn object_transition(
        &self,
        _k: &(),
        a: ActionId,
        j: usize,
        v: Value,
        out: &mut Vec<(Value, f64)>,
    ) {
        out.clear();
        match (a == self.n + j, v) {
            (true, _) => out.push((0, 1.0)),
            (false, 0) => out.extend([(0, 0.9), (1, 0.1)]),
            (false, _) => out.push((1, 1.0)),
        }
    }
    fn shared_reward(&self, _k: &(), a: ActionId) -> f64 {
        if self.inspected(a).is_some() {
            -1.0
        } else {
            0.0
        }
    }
    fn group_reward(&self, _k: &(), a: ActionId, group: &[usize], values: &[Value]) -> f64 {
        match group.iter().position(|&j| a == self.n + j) {
            Some(i) if values[i] == 1 => 10.0,
            Some(_) => -5.0,
            None => 0.0,
        }
    }
    fn reward_bounds(&self, _group: &[usize], _factors: usize) -> (f64, f64) {
        (-5.0, 10.0)
    }
    fn observations(
        &self,
        _: &(),
        a: ActionId,
        group: &[usize],
        values: &[Value],
        out: &mut Vec<(u8, f64)>,
    ) {
        out.clear();
        match self
            .inspected(a)
            .and_then(|j| group.iter().position(|&g| g == j))
        {
            Some(i) if values[i] == 0 => out.extend([(1, 0.8), (2, 0.2)]),
            Some(_) => out.extend([(1, 0.2), (2, 0.8)]),
            None => out.push((NONE, 1.0)),
        }
    }
    fn observation_space(&self, a: ActionId, group: &[usize]) -> Vec<u8> {
        match self.inspected(a) {
            Some(j) if group.contains(&j) => vec![1, 2],
            _ => vec![NONE],
        }
    }
    fn merge(&self, a: u8, b: u8) -> u8 {
        a.max(b) // at most one group reads anything
    }
    fn no_reading(&self) -> u8 {
        NONE
    }
    fn object_likelihood(&self, _: &(), a: ActionId, o: &u8, j: usize, v: Value) -> f64 {
        match (self.inspected(a) == Some(j), Value::from(*o) == v + 1) {
            (false, _) => 1.0,
            (true, true) => 0.8,
            (true, false) => 0.2,
        }
    }
}

/// No hints for the planners: no history summary, no preferred actions, no perturbation.
impl ObjectHints for Bulbs {
    type Summary = ();

    /// An inspection reads one bulb: its group gets the reading, the others none.
    fn group_reading(&self, a: ActionId, group: &[usize], o: &u8) -> Option<u8> {
        Some(match self.inspected(a) {
            Some(j) if group.contains(&j) => *o,
            _ => NONE,
        })
    }
}

/// Run the analysis and the planners; `quick` shrinks every size (for CI).
pub fn run(quick: bool) -> anyhow::Result<()> {
    let bulbs = Arc::new(Bulbs { n: 4 });
    let (seed, h) = (1, 2);
    let partitions = [
        Partition::parse("0,1,2,3", 4)?,
        Partition::parse("0,1/2,3", 4)?,
    ];
    let estimate = EstimateParams {
        samples: 20,
        sigma: SigmaMode::MonteCarlo {
            draws: if quick { 100 } else { 1000 },
        },
        sup: SupMode::Exact {
            max_nodes: 10_000_000,
        },
        horizons: vec![h],
        partitions: partitions.to_vec(),
        instances: 1,
        generation: None,
        instance_file: None,
        reward_scale: Default::default(),
    }
    .check_for(4)?;
    for p in &partitions {
        let u = estimate_unit_on(&bulbs, 0, p, h, &estimate, seed)?;
        println!(
            "|C| = {}: R_hat = {:.3} ± {:.3} (exact supremum, H = {h})",
            p.len(),
            u.r_hat_max,
            u.std_err
        );
    }
    let ns = if quick { vec![100] } else { vec![1000] };
    let joint = JointParams {
        ns: ns.clone(),
        delta: 0.05,
        horizon: h,
        sigma_draws: 100,
        instance_file: None,
        rows_delta: None,
    };
    for row in joint_rows_on(&bulbs, &partitions, &joint, seed, 10_000_000)? {
        for (form, t) in &row.forms {
            println!(
                "|C| = {}, n = {}: {form:?} bound {:.3} (valid for M_C's trees)",
                row.factors, row.n, t.total
            );
        }
    }
    let validate = ValidateParams {
        ns: ns.clone(),
        trials: if quick { 20 } else { 200 },
        delta: 0.05,
        horizon: h,
        partitions: partitions.to_vec(),
        sigma_draws: 100,
        count_agent_cell: false,
        max_nodes: 10_000_000,
        instance_file: None,
    }
    .check_for(4)?;
    for p in &partitions {
        let r = validate_row_on(&bulbs, 1.0, p, ns[0], &validate, seed)?;
        // One form chosen before looking (the Bernstein form, the tightest from n = 100 on the
        // toy), so it holds at delta alone; the smallest of several would need delta split
        // over them (`rademacher::bound::joint::tightest`).
        let chosen = r.joint.coverage_of(Variant::Joint(JointForm::Bernstein));
        if let Some(c) = chosen {
            println!(
                "|C| = {}: p95 joint deviation {:.3}; joint Bernstein bound (valid) {:.3}, exceeded {}/{}",
                p.len(),
                r.joint.deviation_p95,
                c.bound_mean,
                c.exceeded,
                c.trials
            );
        }
    }
    let model = JointModel::new(bulbs);
    let mut search = SearchParams::new(Budget::Sims(if quick { 100 } else { 1000 }));
    search.ucb = 15.0;
    // DESPOT's trials are its budget: fewer than POMCP's simulations, each a deeper search.
    let mut despot = search;
    despot.budget = Budget::Sims(if quick { 10 } else { 100 });
    despot.despot = Some(DespotParams {
        scenarios: if quick { 50 } else { 500 },
        ..DespotParams::default()
    });
    // FV-POMCP: one tree per bulb, each backing up its own bulb's reward, built afresh
    // every step.
    let mut fv = search;
    fv.reuse = false;
    fv.fv = Some(FvParams::new(
        &Partition::canonical(4, 4)?,
        None,
        FvBackup::Factor,
    )?);
    let (search, despot, fv) = (search.check()?, despot.check()?, fv.check()?);
    for kind in [
        PlannerKind::Pomcp,
        PlannerKind::OoPomcp,
        PlannerKind::Despot,
        PlannerKind::OoDespot,
        PlannerKind::FvPomcp,
    ] {
        let p = match kind {
            PlannerKind::FvPomcp => &fv,
            k if k.is_despot() => &despot,
            _ => &search,
        };
        let trials = run_trials(&model, kind, p, 30, if quick { 4 } else { 50 }, seed)?;
        let mean = trials.iter().map(|t| t.discounted_return).sum::<f64>() / trials.len() as f64;
        println!(
            "{}: mean discounted return {mean:.2} over {} episodes of 30 steps",
            kind.name(),
            trials.len()
        );
    }
    Ok(())
}

#[allow(dead_code)] // a test includes this file and calls `run`
fn main() -> anyhow::Result<()> {
    run(false)
}
