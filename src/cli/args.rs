//! Shared argument types and parsers. Every parser names the value it rejects and what is
//! allowed, in one line.

use crate::domains::line_sense::{GenParams, LineSense};
use crate::domains::pomdp_file::PomdpTables;
use crate::domains::spec::{DomainSpec, RockSampleParams};
use crate::domains::tabular::TabularSpec;
use crate::error::{Error, Result};
use crate::experiment::estimate::generate_instances;
use crate::model::partition::Partition;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// Parse a count (a whole number `>= 0`).
pub fn count(s: &str) -> std::result::Result<usize, String> {
    let t = s.trim();
    if t.starts_with('-') {
        return Err(format!("{t} is negative: allowed a whole number >= 0"));
    }
    t.parse::<usize>()
        .map_err(|_| format!("'{t}' is not a count: allowed a whole number >= 0"))
}

/// Parse a count that must be at least 1 (simulations, trials, steps, particles, depth):
/// 0 and a negative number get the same range in their message.
pub fn positive(s: &str) -> std::result::Result<usize, String> {
    let t = s.trim();
    if t.starts_with('-') {
        return Err(format!("{t} is negative: allowed a whole number >= 1"));
    }
    match t.parse::<usize>() {
        Ok(0) => Err("0 is out of range: allowed a whole number >= 1".to_string()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("'{t}' is not a count: allowed a whole number >= 1")),
    }
}

/// Parse a 64-bit seed.
pub fn seed(s: &str) -> std::result::Result<u64, String> {
    s.trim().parse::<u64>().map_err(|_| {
        format!("'{s}' is not a seed: allowed a whole number in 0..=18446744073709551615")
    })
}

/// Parse `--shard I/N`.
pub fn shard(s: &str) -> std::result::Result<crate::experiment::runner::Shard, String> {
    s.parse().map_err(|e: Error| e.to_string())
}

/// Parse a finite number.
pub fn number(s: &str) -> std::result::Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("'{s}' is not a finite number")),
    }
}

/// Parse Rock Sample's `M,N` (grid side, rocks).
pub fn size(text: &str) -> std::result::Result<(usize, usize), String> {
    let bad =
        || format!("'{text}' is not M,N: allowed two whole numbers, grid side and rocks, like 4,4");
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [m, n] => Ok((m.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?)),
        _ => Err(bad()),
    }
}

/// The domains an analysis runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DomainName {
    /// The paper's Appendix B toy (objects on a line).
    Toy,
    /// Rock Sample RS(m, n); the rocks are the objects.
    Rocksample,
}

/// Which domain an analysis runs on.
#[derive(Debug, Clone, Args)]
pub struct DomainArgs {
    /// The domain.
    #[arg(long, value_enum, default_value = "toy")]
    pub domain: DomainName,
    /// Rock Sample's grid side and rock count, `m,n`, with --domain rocksample [default: 4,4].
    #[arg(long, value_name = "M,N", value_parser = size)]
    pub size: Option<(usize, usize)>,
    /// A model of your own from arrays, as JSON (the book, "Bring your own domain";
    /// `models/light_bulbs.json`), in place of --domain.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["domain", "size", "pomdp", "model_json"])]
    pub model: Option<PathBuf>,
    /// The same model as JSON text (the Python package passes its arrays this way).
    #[arg(long, value_name = "JSON", hide = true, conflicts_with_all = ["domain", "size", "pomdp"])]
    pub model_json: Option<String>,
    /// A `.pomdp` file (Cassandra's format), the whole state one object, in place of --domain.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["domain", "size"])]
    pub pomdp: Option<PathBuf>,
}

impl DomainArgs {
    /// The instances of a run: the toy's from `model` (generated or read), or the one Rock
    /// Sample layout (seeded by `seed` for sizes without a standard layout); the generation
    /// parameters and the instance file, if any.
    pub fn resolve(
        &self,
        model: &ModelArgs,
        count: Option<usize>,
        default_count: usize,
        seed: u64,
    ) -> Result<(Vec<DomainSpec>, Option<GenParams>, Option<String>)> {
        if let Some((tabular, name)) = self.tabular()? {
            model.reject_for(&name)?;
            if let Some(n) = count.filter(|&n| n != 1) {
                return Err(Error::range(
                    "--instances",
                    n,
                    format!("1 with {name} (one model)"),
                ));
            }
            tabular.check()?;
            return Ok((vec![DomainSpec::Tabular { tabular }], None, Some(name)));
        }
        match self.domain {
            DomainName::Toy => {
                if let Some((m, n)) = self.size {
                    return Err(Error::invalid(
                        "--size",
                        format!(
                            "{m},{n} is Rock Sample's; the toy takes --objects and --locations"
                        ),
                    ));
                }
                let (inst, gen, file) = model.resolve(count, default_count, seed)?;
                Ok((inst.into_iter().map(DomainSpec::Toy).collect(), gen, file))
            }
            DomainName::Rocksample => {
                model.reject_for("rocksample")?;
                if let Some(n) = count.filter(|&n| n != 1) {
                    return Err(Error::range(
                        "--instances",
                        n,
                        "1 with --domain rocksample (one layout)",
                    ));
                }
                let (size, rocks) = self.size.unwrap_or((4, 4));
                let spec = DomainSpec::rock_sample(RockSampleParams {
                    size,
                    rocks,
                    joint: false,
                    layout_seed: seed,
                })?;
                Ok((vec![spec], None, None))
            }
        }
    }
}

impl DomainArgs {
    /// The tabular model that `--model`, `--model-json` or `--pomdp` gives, with the name a
    /// record gives its source (the file, or `--model-json`).
    fn tabular(&self) -> Result<Option<(TabularSpec, String)>> {
        if let Some(found) = read_tabular(self.model.as_deref(), self.model_json.as_deref())? {
            return Ok(Some(found));
        }
        if let Some(path) = &self.pomdp {
            let tables = PomdpTables::load(path)?;
            return Ok(Some((
                TabularSpec::from_pomdp(&tables)?,
                path.display().to_string(),
            )));
        }
        Ok(None)
    }
}

/// The tabular model of `--model FILE` or `--model-json TEXT` (the file first), with the name a
/// record gives its source; `None` when neither is given.
pub fn read_tabular(
    file: Option<&std::path::Path>,
    json: Option<&str>,
) -> Result<Option<(TabularSpec, String)>> {
    let limits = crate::limits::Limits::current();
    let spec: TabularSpec = if let Some(path) = file {
        // The text, and the arrays read from it (8 bytes a number, a number at least 2 bytes
        // of text). `TabularSpec` denies unknown fields itself, so no `Value` tree is built.
        let bytes = std::fs::metadata(path).map_or(0, |m| m.len()) as f64;
        limits.memory(
            &format!("reading --model {}", path.display()),
            "the file's length",
            5.0 * bytes,
        )?;
        crate::io::read_json(path, "--model")?
    } else if let Some(text) = json {
        serde_json::from_str(text).map_err(|e| Error::invalid("--model-json", e.to_string()))?
    } else {
        return Ok(None);
    };
    limits.memory(
        "the --model tables, their copies and the record",
        "the model's size",
        TabularSpec::run_bytes(spec.numbers()),
    )?;
    let name = file.map_or_else(|| "--model-json".into(), |p| p.display().to_string());
    Ok(Some((spec, name)))
}

/// The model: either generated instances (with these parameters) or one instance file.
#[derive(Debug, Clone, Args)]
pub struct ModelArgs {
    /// Read the instance from FILE (written by `rademacher instance`); fixes the model.
    #[arg(long, value_name = "FILE",
          conflicts_with_all = ["objects", "locations", "gamma", "rho", "noise_sd", "noise_trunc", "bonus_scale"])]
    pub instance: Option<PathBuf>,
    /// Number of objects n [default: 4].
    #[arg(long, value_parser = count, allow_negative_numbers = true)]
    pub objects: Option<usize>,
    /// Number of cells L [default: 10].
    #[arg(long, value_parser = count, allow_negative_numbers = true)]
    pub locations: Option<usize>,
    /// Discount gamma in [0, 1) [default: 0.95].
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub gamma: Option<f64>,
    /// Dependency weight rho of sense readings, in [0, 1] [default: 0.5].
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub rho: Option<f64>,
    /// Reward noise standard deviation [default: 0.1].
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub noise_sd: Option<f64>,
    /// Reward noise truncation [default: 0.3].
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub noise_trunc: Option<f64>,
    /// Bonus scale: r_o[l][k] ~ U[0, scale * k] [default: 10].
    #[arg(long, value_parser = number, allow_negative_numbers = true)]
    pub bonus_scale: Option<f64>,
}

impl ModelArgs {
    /// Only an instance file (or generated defaults when `None`).
    pub fn from_instance(instance: Option<PathBuf>) -> Self {
        Self {
            instance,
            objects: None,
            locations: None,
            gamma: None,
            rho: None,
            noise_sd: None,
            noise_trunc: None,
            bonus_scale: None,
        }
    }

    /// An error if any toy flag is given for another domain (a flag is never silently ignored).
    pub fn reject_for(&self, domain: &str) -> Result<()> {
        let given = [
            ("--instance", self.instance.is_some()),
            ("--objects", self.objects.is_some()),
            ("--locations", self.locations.is_some()),
            ("--gamma", self.gamma.is_some()),
            ("--rho", self.rho.is_some()),
            ("--noise-sd", self.noise_sd.is_some()),
            ("--noise-trunc", self.noise_trunc.is_some()),
            ("--bonus-scale", self.bonus_scale.is_some()),
        ];
        match given.iter().find(|(_, g)| *g) {
            Some((flag, _)) => Err(Error::invalid(
                *flag,
                format!("is a toy-domain flag; --domain {domain} does not take it"),
            )),
            None => Ok(()),
        }
    }

    /// Generation parameters from the flags and the defaults.
    pub fn gen_params(&self) -> Result<GenParams> {
        let d = GenParams::default();
        let p = GenParams {
            objects: self.objects.unwrap_or(d.objects),
            locations: self.locations.unwrap_or(d.locations),
            gamma: self.gamma.unwrap_or(d.gamma),
            rho: self.rho.unwrap_or(d.rho),
            noise_sd: self.noise_sd.unwrap_or(d.noise_sd),
            noise_trunc: self.noise_trunc.unwrap_or(d.noise_trunc),
            bonus_scale: self.bonus_scale.unwrap_or(d.bonus_scale),
        };
        p.validate()?;
        Ok(p)
    }

    /// The instances of a run, the generation parameters (if generated) and the file (if read).
    pub fn resolve(
        &self,
        count: Option<usize>,
        default_count: usize,
        seed: u64,
    ) -> Result<(Vec<LineSense>, Option<GenParams>, Option<String>)> {
        match &self.instance {
            Some(path) => {
                if let Some(n) = count.filter(|&n| n != 1) {
                    return Err(Error::range(
                        "--instances",
                        n,
                        "1 with --instance FILE (the file holds one instance)",
                    ));
                }
                let inst = LineSense::load(path)?;
                Ok((vec![inst], None, Some(path.display().to_string())))
            }
            None => {
                let n = count.unwrap_or(default_count);
                if n == 0 {
                    return Err(Error::range("--instances", 0, "at least 1"));
                }
                let gen = self.gen_params()?;
                Ok((generate_instances(&gen, n, seed)?, Some(gen), None))
            }
        }
    }
}

/// The factorisations of a run: `--factors` counts or `--partition` texts.
#[derive(Debug, Clone, Args)]
pub struct FactorArgs {
    /// Factor counts |C|, one or a list (canonical partitions) [default: 1..n].
    #[arg(long, value_parser = count, value_delimiter = ',', allow_negative_numbers = true, conflicts_with = "partition")]
    pub factors: Option<Vec<usize>>,
    /// An explicit partition such as 0,1/2/3 (repeat for several).
    #[arg(long, value_name = "GROUPS")]
    pub partition: Vec<String>,
}

impl FactorArgs {
    /// The partitions of `objects` objects (default: every canonical count 1..=n).
    pub fn partitions(&self, objects: usize) -> Result<Vec<Partition>> {
        if !self.partition.is_empty() {
            return self
                .partition
                .iter()
                .map(|t| Partition::parse(t, objects))
                .collect();
        }
        match &self.factors {
            Some(ms) => ms
                .iter()
                .map(|&m| Partition::canonical(objects, m))
                .collect(),
            None => (1..=objects)
                .map(|m| Partition::canonical(objects, m))
                .collect(),
        }
    }
}

/// A clap parser for a library enum, by the names its JSON records use (serde's kebab-case):
/// clap lists them in its one-line error and in `--help`, and the library keeps no clap
/// derive. `names` must be exactly the enum's names (a test holds every list to it).
pub fn named<T>(names: &'static [&'static str]) -> impl clap::builder::TypedValueParser<Value = T>
where
    T: serde::de::DeserializeOwned + Clone + Send + Sync + 'static,
{
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(names).map(|s| {
        serde_json::from_value(serde_json::Value::String(s)).expect("a listed name is the enum's")
    })
}

/// A clap parser for a switch spelt `on` or `off`.
pub fn on_off() -> impl clap::builder::TypedValueParser<Value = bool> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(["on", "off"]).map(|s| s == "on")
}

/// The names of the library enums the CLI takes.
pub const REWARD_SCALES: &[&str] = &["split", "equal"];
/// [`crate::planner::episode::Baseline`]'s names.
pub const BASELINES: &[&str] = &["known", "random"];
/// [`crate::planner::Knowledge`]'s names.
pub const KNOWLEDGE: &[&str] = &["pure", "legal", "smart"];
/// [`crate::planner::Rollout`]'s names.
pub const ROLLOUTS: &[&str] = &["pure", "legal", "smart", "hidden-state"];
/// [`crate::planner::clock::Clock`]'s names.
pub const CLOCKS: &[&str] = &["wall", "cpu"];
/// [`crate::domains::spec::DomainName`]'s names.
pub const PLAN_DOMAINS: &[&str] = &["tiger", "rocksample", "joint-rocksample", "cdap", "mos"];

#[cfg(test)]
mod named_tests {
    use super::*;

    /// Every listed name parses to a variant, and the variants serialise back to exactly the
    /// list (so none is missing from it).
    #[test]
    fn every_list_is_its_enums_names() {
        fn check<T: serde::de::DeserializeOwned + serde::Serialize>(names: &[&str], all: &[T]) {
            for n in names {
                serde_json::from_value::<T>(serde_json::Value::String(n.to_string()))
                    .unwrap_or_else(|e| panic!("{n}: {e}"));
            }
            let back: Vec<String> = all
                .iter()
                .map(|v| {
                    serde_json::to_value(v)
                        .unwrap()
                        .as_str()
                        .unwrap()
                        .to_string()
                })
                .collect();
            assert_eq!(back, names);
        }
        use crate::domains::spec::DomainName;
        use crate::model::object::RewardScale;
        use crate::planner::episode::Baseline;
        use crate::planner::{Knowledge, Rollout};
        check(REWARD_SCALES, &[RewardScale::Split, RewardScale::Equal]);
        check(BASELINES, &[Baseline::Known, Baseline::Random]);
        check(
            KNOWLEDGE,
            &[Knowledge::Pure, Knowledge::Legal, Knowledge::Smart],
        );
        check(
            ROLLOUTS,
            &[
                Rollout::Pure,
                Rollout::Legal,
                Rollout::Smart,
                Rollout::HiddenState,
            ],
        );
        check(
            CLOCKS,
            &[
                crate::planner::clock::Clock::Wall,
                crate::planner::clock::Clock::Cpu,
            ],
        );
        check(
            PLAN_DOMAINS,
            &[
                DomainName::Tiger,
                DomainName::Rocksample,
                DomainName::JointRocksample,
                DomainName::Cdap,
                DomainName::Mos,
            ],
        );
    }
}
