//! A sweep record's summary: the full-information ceilings, the tables and the paired comparisons.

use super::*;

/// A Rock Sample panel's full-information ceiling: the best expected discounted return of an
/// agent told the rocks, over the episode length ([`crate::domains::rock_ceiling`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ceiling {
    /// The panel, e.g. `Joint RS(11,11)`.
    pub panel: String,
    /// Steps per episode it is computed over.
    pub horizon: usize,
    /// The ceiling.
    pub value: f64,
}

/// The ceilings of the definition's Rock Sample panels, in panel order. Joint RS shares its
/// layout and its ceiling with RS of the same size (checks are worth nothing to an agent told
/// the rocks), so each size and horizon is computed once.
pub fn ceilings(def: &Fig4Def) -> Result<Vec<Ceiling>> {
    let mut out: Vec<Ceiling> = Vec::new();
    let mut done: Vec<((usize, usize), usize, f64)> = Vec::new();
    for s in &def.series {
        let (DomainName::Rocksample | DomainName::JointRocksample, Some(size)) = (s.domain, s.size)
        else {
            continue;
        };
        if out.iter().any(|c| c.panel == s.panel()) {
            continue;
        }
        let horizon = point_params(def, s, (1, None), 1)?.steps;
        let value = match done.iter().find(|d| (d.0, d.1) == (size, horizon)) {
            Some(d) => d.2,
            None => {
                let mut rs = RockSample::new(size.0, size.1, false, def.seed)?;
                rs.set_gamma(def.gamma)?;
                let v = full_information_ceiling(&rs, horizon)?;
                done.push((size, horizon, v));
                v
            }
        };
        out.push(Ceiling {
            panel: s.panel(),
            horizon,
            value,
        });
    }
    Ok(out)
}

impl Fig4Record {
    /// The reference matching a point, if the definition has one.
    pub fn reference_of(&self, p: &Fig4Point) -> Option<&Reference> {
        let s = &self.definition.series[p.series];
        self.definition.reference.iter().find(|r| {
            r.domain == s.domain
                && Some(r.size) == s.size
                && r.rollout == s.rollout
                && r.sims == p.sims
        })
    }

    /// A sweep against pedestrians: a table per budget, a row per count, a column per series,
    /// and beside them, for each POMCP (DESPOT) line that has an OO-POMCP (OO-DESPOT) twin, the
    /// paired OO - plain z and the ratio of their decision times per step (planning plus
    /// update), headed by the POMCP line's belief or by "DESPOT" (`None` for other sweeps). A
    /// point short of its trials says how many it has.
    pub fn pivot(&self) -> Option<String> {
        let def = &self.definition;
        if def.pedestrians.is_empty() {
            return None;
        }
        let point = |i: usize, sims: u64, n: usize| {
            (self.points.iter())
                .find(|p| p.series == i && p.sims == sims && p.pedestrians == Some(n))
        };
        // POMCP's belief in a word: rescue, reference, weighted (under the reference rule).
        let short = |s: &Series| match (s.search.filter, s.search.on_deprivation) {
            (Some(Filter::Weighted { .. }), Some(Deprivation::Reference)) => "weighted",
            (Some(Filter::Weighted { .. }), _) => "weighted, rescue",
            (_, Some(Deprivation::Reference)) => "reference",
            _ => "rescue",
        };
        // A line in a word: a POMCP line by its belief, any other by its planner's name.
        let label = |s: &Series| match s.planner {
            PlannerKind::Pomcp => short(s),
            p => p.name(),
        };
        let name = |s: &Series| match s.planner {
            PlannerKind::Pomcp => format!("POMCP ({})", label(s)),
            _ => label(s).to_string(),
        };
        // (POMCP line, its OO-POMCP twin) pairs.
        let twins: Vec<(usize, usize)> = (0..def.series.len())
            .flat_map(|i| (0..def.series.len()).map(move |j| (i, j)))
            .filter(|&(i, j)| pomcp_twin(&def.series[i], &def.series[j]))
            .collect();
        // The budgets and counts of the points present (a quick run's are not the
        // definition's), in the definition's order when none are.
        let present = |f: fn(&Fig4Point) -> Option<u64>, all: Vec<u64>| {
            let mut v: Vec<u64> = self.points.iter().filter_map(f).collect();
            v.sort_unstable();
            v.dedup();
            if v.is_empty() {
                all
            } else {
                v
            }
        };
        let budgets = present(|p| Some(p.sims), def.sims.clone());
        let counts = present(
            |p| p.pedestrians.map(|n| n as u64),
            def.pedestrians.iter().map(|&n| n as u64).collect(),
        );
        let mut out = String::new();
        for &sims in &budgets {
            let mut head = format!("{} per step\n\n| pedestrians |", def.budget.show(sims));
            let mut rule = String::from("|---|");
            for s in &def.series {
                head += &format!(" {} |", name(s));
                rule += "---|";
            }
            for &(i, _) in &twins {
                let label = label(&def.series[i]);
                head += &format!(" z, {label} | time, {label} / OO |");
                rule += "---|---|";
            }
            out += &format!("{head}\n{rule}\n");
            for n in counts.iter().map(|&n| n as usize) {
                out += &format!("| {n} |");
                for i in 0..def.series.len() {
                    out += &match point(i, sims, n) {
                        None => " - |".to_string(),
                        Some(p) if p.trials_done < p.trials => {
                            format!(
                                " {:.1} ± {:.1} ({} of {}) |",
                                p.mean, p.se, p.trials_done, p.trials
                            )
                        }
                        Some(p) => format!(" {:.1} ± {:.1} |", p.mean, p.se),
                    };
                }
                for &(i, j) in &twins {
                    let z = point(i, sims, n).zip(point(j, sims, n)).and_then(|(a, b)| {
                        (self.paired.iter())
                            .find(|c| c.a == a.record && c.b == b.record)
                            .and_then(|c| c.z)
                    });
                    out += &z.map_or(" - |".into(), |z| format!(" {z:+.1} |"));
                    let ratio = point(i, sims, n)
                        .zip(point(j, sims, n))
                        .map(|(a, b)| a.decision_seconds() / b.decision_seconds())
                        .filter(|r| r.is_finite());
                    out += &ratio.map_or(" - |".into(), |r| format!(" {r:.2} |"));
                }
                out += "\n";
            }
            out += "\n";
        }
        Some(out)
    }

    /// The markdown table of the points, a row per point (after the pivot, for a sweep
    /// against pedestrians).
    pub fn table(&self) -> String {
        let mut out = self.pivot().map_or(String::new(), |p| p + "\n");
        out += &String::from(
            "| series | budget | trials | discounted return | reference | z (combined SE) | steps | sims/s | ms per step (planning + update) | deprivations |\n|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for p in &self.points {
            let s = &self.definition.series[p.series];
            let reference = self
                .reference_of(p)
                .map_or("-".to_string(), |r| format!("{:.2} ± {:.2}", r.mean, r.se));
            let z = p.z_vs_reference.map_or("-".into(), |z| format!("{z:+.1}"));
            let peds = p
                .pedestrians
                .map_or(String::new(), |n| format!(", pedestrians = {n}"));
            out += &format!(
                "| {}{peds} | {} | {} | {:.2} ± {:.2} | {reference} | {z} | {:.1} | {:.0} | {:.2} + {:.2} | {} |\n",
                s.label(),
                self.definition.budget.show(p.sims),
                crate::experiment::sweep::done_of(p.trials_done, p.trials),
                p.mean,
                p.se,
                p.steps_mean,
                p.sims_per_second_mean,
                1e3 * p.seconds_per_step,
                1e3 * p.update_seconds_per_step,
                p.deprivations_total
            );
        }
        if !self.ceilings.is_empty() {
            let each: Vec<String> = (self.ceilings.iter())
                .map(|c| format!("{} {:.2} ({} steps)", c.panel, c.value, c.horizon))
                .collect();
            out += &format!(
                "\nFull-information ceilings (exact expected return of an agent told the rocks; no policy beats them): {}.\n",
                each.join(", ")
            );
        }
        if !self.paired.is_empty() {
            out += &paired::table(&self.paired, 2);
        }
        out
    }
}

/// Whether `a` is the particle twin of the object-oriented series `b` (POMCP of OO-POMCP,
/// DESPOT of OO-DESPOT, with the same DESPOT settings): the same line in everything but the
/// planner and POMCP's own settings (the transforms, the deprivation rule and the filter,
/// which the exact belief does not use). The lines' scales (`trials`, `max_budget`) may differ:
/// the pair is taken over the trials both have.
pub fn pomcp_twin(a: &Series, b: &Series) -> bool {
    let oo = match a.planner {
        PlannerKind::Pomcp => PlannerKind::OoPomcp,
        PlannerKind::Despot => PlannerKind::OoDespot,
        _ => return false,
    };
    b.planner == oo
        && Series {
            planner: oo,
            search: LineSearch {
                ucb: a.search.ucb,
                despot: a.search.despot,
                ..b.search.clone()
            },
            trials: b.trials,
            max_budget: b.max_budget,
            ..a.clone()
        } == *b
}

/// Whether `a` is the OO-POMCP line of the FV-POMCP series `b`: the same line in everything
/// but the planner and FV-POMCP's factors, so the pair differs in the search alone (both over
/// the exact factored belief), whatever their scales.
pub fn fv_twin(a: &Series, b: &Series) -> bool {
    a.planner == PlannerKind::OoPomcp
        && b.planner == PlannerKind::FvPomcp
        && Series {
            planner: PlannerKind::FvPomcp,
            search: LineSearch {
                fv: b.search.fv,
                ..a.search.clone()
            },
            trials: b.trials,
            max_budget: b.max_budget,
            ..a.clone()
        } == *b
}

/// A point's place in a comparison label: the budget in its unit (`100 sims`, `10 ms`), and
/// the pedestrians when there are.
pub fn at(unit: BudgetUnit, sims: u64, peds: Option<usize>) -> String {
    let budget = unit.show(sims);
    match peds {
        Some(1) => format!("{budget}, 1 pedestrian"),
        Some(n) => format!("{budget}, {n} pedestrians"),
        None => budget,
    }
}

/// Every planner and budget comparison among `points` (see the module notes).
pub fn comparisons(def: &Fig4Def, points: &[PointTrials], by_budget: bool) -> Vec<Paired> {
    let mut out = Vec::new();
    let series = &def.series;
    for b in points.iter() {
        let s = &series[b.series];
        if !s.planner.is_object_oriented() && s.planner != PlannerKind::FvPomcp {
            continue;
        }
        let twins = (points.iter()).filter(|a| {
            let t = &series[a.series];
            (pomcp_twin(t, s) || fv_twin(t, s)) && (a.sims, a.count) == (b.sims, b.count)
        });
        for a in twins {
            let pomcp = &series[a.series];
            let what = format!(
                "{}, {}, {}: {} - {}{}",
                s.panel(),
                s.settings(),
                at(def.budget, b.sims, b.count),
                s.search.planner_name(s.planner),
                pomcp.search.planner_name(pomcp.planner),
                belief_label(
                    pomcp.planner,
                    pomcp.search.on_deprivation,
                    pomcp.search.filter
                )
            );
            out.extend(paired::paired(what, a, b));
        }
    }
    if !by_budget {
        return out;
    }
    for (i, s) in series.iter().enumerate() {
        let mut mine: Vec<&PointTrials> = points.iter().filter(|p| p.series == i).collect();
        mine.sort_by_key(|p| p.sims);
        let mut pairs: Vec<(&PointTrials, &PointTrials)> =
            mine.windows(2).map(|w| (w[0], w[1])).collect();
        if mine.len() > 2 {
            pairs.push((mine[0], mine[mine.len() - 1]));
        }
        for (a, b) in pairs {
            let what = format!(
                "{}: {} - {}",
                s.label(),
                def.budget.show(b.sims),
                def.budget.show(a.sims)
            );
            out.extend(paired::paired(what, a, b));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(json: &str) -> Series {
        serde_json::from_str(json).unwrap()
    }

    /// An RS(7,8) line with smart rollouts, `reuse` as given, and `extra` fields.
    fn rs_line(planner: &str, reuse: bool, extra: &str) -> Series {
        series(&format!(
            r#"{{"domain": "rocksample", "size": [7, 8], "planner": "{planner}", "tree": "legal", "rollout": "smart", "reuse": {reuse}{extra}}}"#
        ))
    }

    /// The twin of an object-oriented line: POMCP of OO-POMCP whatever POMCP's own belief
    /// settings, at the same UCB constant, DESPOT of OO-DESPOT only at the same DESPOT
    /// settings (AR-DESPOT is no twin of OO-DESPOT), and never across sizes or rollouts.
    #[test]
    fn twins_share_everything_but_the_belief() {
        let line = |planner: &str, extra: &str| rs_line(planner, true, extra);
        let oo = line("oo-pomcp", "");
        assert!(pomcp_twin(&line("pomcp", ""), &oo));
        assert!(pomcp_twin(
            &line("pomcp", r#", "on_deprivation": "reference""#),
            &oo
        ));
        // The same UCB constant, not another.
        let c2 = line("oo-pomcp", r#", "ucb": 2.0"#);
        assert!(pomcp_twin(&line("pomcp", r#", "ucb": 2.0"#), &c2));
        assert!(!pomcp_twin(&line("pomcp", r#", "ucb": 5.0"#), &c2));
        assert!(!pomcp_twin(&line("oo-pomcp", ""), &oo));
        let oo_despot = line("oo-despot", "");
        assert!(pomcp_twin(&line("despot", ""), &oo_despot));
        let ar = r#", "despot": {"scenarios": 500, "xi": 0.95, "lambda": 0.1}"#;
        assert!(!pomcp_twin(&line("despot", ar), &oo_despot));
        assert!(pomcp_twin(&line("despot", ar), &line("oo-despot", ar)));
        let mut other = line("despot", "");
        other.size = Some((11, 11));
        assert!(!pomcp_twin(&other, &oo_despot));
        other = line("despot", "");
        other.rollout = Rollout::Legal;
        assert!(!pomcp_twin(&other, &oo_despot));
        // A line at its own scale is still a twin.
        let mut small = line("pomcp", "");
        (small.trials, small.max_budget) = (Some(100), Some(4096));
        assert!(pomcp_twin(&small, &oo));
    }

    /// FV-POMCP's twin is the OO-POMCP line equal in all but the planner and the factors: the
    /// same reuse, rollout and UCB constant.
    #[test]
    fn fv_twins_differ_in_the_search_alone() {
        let line = |planner: &str, extra: &str| rs_line(planner, false, extra);
        let oo = line("oo-pomcp", "");
        assert!(fv_twin(&oo, &line("fv-pomcp", "")));
        assert!(fv_twin(&oo, &line("fv-pomcp", r#", "fv": {"group": 2}"#)));
        assert!(fv_twin(&oo, &line("fv-pomcp", r#", "trials": 100"#)));
        assert!(!fv_twin(&line("pomcp", ""), &line("fv-pomcp", "")));
        assert!(!fv_twin(&oo, &line("fv-pomcp", r#", "ucb": 5.0"#)));
        let mut reused = oo.clone();
        reused.reuse = true;
        assert!(!fv_twin(&reused, &line("fv-pomcp", "")));
        assert!(!pomcp_twin(&oo, &line("fv-pomcp", "")));
        assert_eq!(
            line("fv-pomcp", r#", "fv": {"group": 2}"#).stem(),
            "rs7-8-fv-pomcp-smart-noreuse-g2"
        );
        assert_eq!(
            line("fv-pomcp", r#", "fv": {"group": 2, "backup": "global"}"#).settings(),
            "smart rollout, no reuse, factors of 2, global backup"
        );
    }
}
