//! A series of Figure 4: its planner, belief rule, knowledge and labels.

use super::*;

/// One line of the figure: everything of a plan run but the budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Series {
    /// `rocksample`, `joint-rocksample` or `cdap`.
    pub domain: DomainName,
    /// Rock Sample's grid side and rocks (absent for CDAP).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub size: Option<(usize, usize)>,
    /// The planner.
    pub planner: PlannerKind,
    /// Tree knowledge.
    pub tree: Knowledge,
    /// Rollout knowledge.
    pub rollout: Rollout,
    /// Keep the subtree under the real step (false: the reference's fresh tree every step).
    pub reuse: bool,
    /// Trials per point for this line, in place of the definition's (under `--quick`, the
    /// smaller of this and the quick scale's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trials: Option<usize>,
    /// The largest budget this line runs at: it has no points at the definition's larger
    /// ones (a costly planner drawn over the cheaper budgets).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_budget: Option<u64>,
    /// Its search settings, each in place of the definition's; the UCB constant, the
    /// deprivation rule and the filter are named in the stem and the label when given.
    #[serde(flatten)]
    pub search: LineSearch,
}

/// The stem suffix of a POMCP line's belief: `-ref` for the reference's deprivation rule,
/// `-weighted` for the weighted filter (nothing for the rescue and the exact filter, the
/// committed points' settings).
pub fn belief_stem(rule: Option<Deprivation>, filter: Option<Filter>) -> String {
    let rule = match rule {
        Some(Deprivation::Reference) => "-ref",
        _ => "",
    };
    let filter = match filter {
        Some(Filter::Weighted { .. }) => "-weighted",
        _ => "",
    };
    format!("{filter}{rule}")
}

/// The label part of a POMCP line's belief: `, weighted filter` for that filter, then the
/// deprivation rule, `, reference rule` or `, rescue` (a line that names none ran under the
/// rescue); nothing for OO-POMCP, whose exact belief uses neither.
pub fn belief_label(
    planner: PlannerKind,
    rule: Option<Deprivation>,
    filter: Option<Filter>,
) -> String {
    if planner != PlannerKind::Pomcp {
        return String::new();
    }
    let mut out = String::new();
    if let Some(Filter::Weighted { .. }) = filter {
        out += ", weighted filter";
    }
    out += match rule {
        Some(Deprivation::Reference) => ", reference rule",
        _ => ", rescue",
    };
    out
}

impl Series {
    /// `rs11-11-pomcp-legal-reuse`, and the like.
    pub fn stem(&self) -> String {
        let planner = match self.planner {
            PlannerKind::Pomcp => "pomcp",
            PlannerKind::OoPomcp => "oo-pomcp",
            PlannerKind::Despot => "despot",
            PlannerKind::OoDespot => "oo-despot",
            PlannerKind::FvPomcp => "fv-pomcp",
        };
        let k = |t: &str| t.to_string();
        let tree = match self.tree {
            Knowledge::Legal => String::new(),
            Knowledge::Pure => k("-tree-pure"),
            Knowledge::Smart => k("-tree-smart"),
        };
        let l = &self.search;
        let ucb = l.ucb.map_or(String::new(), |c| format!("-c{c}"));
        let transforms = l.transforms.map_or(String::new(), |t| format!("-t{t}"))
            + &l.transform_attempts
                .map_or(String::new(), |t| format!("-a{t}"));
        let rule = belief_stem(self.search.on_deprivation, self.search.filter);
        format!(
            "{}-{planner}-{}{tree}-{}{ucb}{transforms}{}{}{rule}",
            self.domain_stem(),
            rollout_name(self.rollout),
            if self.reuse { "reuse" } else { "noreuse" },
            l.despot_stem(),
            l.fv_stem()
        )
    }

    fn domain_stem(&self) -> String {
        let (m, n) = self.size.unwrap_or_default();
        match self.domain {
            DomainName::JointRocksample => format!("jrs{m}-{n}"),
            DomainName::Rocksample => format!("rs{m}-{n}"),
            DomainName::Cdap => "cdap".into(),
            DomainName::Mos => "mos".into(),
            DomainName::Tiger => "tiger".into(),
            DomainName::Pomdp => "pomdp".into(),
            DomainName::Tabular => "tabular".into(),
        }
    }

    /// A label for legends and tables.
    pub fn label(&self) -> String {
        format!("{} {}", self.panel(), self.line_name())
    }

    /// The line's planner and settings without its panel, e.g. `POMCP, smart rollout,
    /// rescue`: what one line is called in every panel and every Figure 4.
    pub fn line_name(&self) -> String {
        format!(
            "{}, {}",
            self.search.planner_name(self.planner),
            self.settings()
        )
    }

    /// The knowledge, reuse and UCB part of the label, e.g. `legal rollout, no reuse` or
    /// `smart rollout, c = 5` (the constant only where the line sets its own), then POMCP's
    /// belief rule or FV-POMCP's factors.
    pub fn settings(&self) -> String {
        format!(
            "{} rollout{}{}{}{}",
            rollout_name(self.rollout),
            if self.reuse { "" } else { ", no reuse" },
            self.search
                .ucb
                .map_or(String::new(), |c| format!(", c = {c}")),
            belief_label(self.planner, self.search.on_deprivation, self.search.filter),
            self.search.fv_label(self.planner)
        )
    }

    /// The domain and size, e.g. `RS(11,11)`.
    pub fn panel(&self) -> String {
        let (m, n) = self.size.unwrap_or_default();
        match self.domain {
            DomainName::JointRocksample => format!("Joint RS({m},{n})"),
            DomainName::Rocksample => format!("RS({m},{n})"),
            DomainName::Cdap => "CDAP".into(),
            DomainName::Mos => "MOS".into(),
            DomainName::Tiger => "Tiger".into(),
            DomainName::Pomdp => "POMDP file".into(),
            DomainName::Tabular => "tabular model".into(),
        }
    }
}

/// The short name of a rollout knowledge level, as point files spell it.
pub fn rollout_name(r: Rollout) -> &'static str {
    match r {
        Rollout::Pure => "pure",
        Rollout::Legal => "legal",
        Rollout::Smart => "smart",
        Rollout::HiddenState => "hidden-state",
    }
}
