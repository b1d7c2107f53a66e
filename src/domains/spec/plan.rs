//! # Which domain a plan run is on
//!
//! [`PlanDomain`] names a planning domain with its settings, one variant per domain, so a
//! Rock Sample run cannot carry CDAP's pedestrians. [`PlanDomain::build`] makes its model, a
//! [`PlanModel`], once; [`with_plan_model!`](crate::with_plan_model) runs generic code on it.
//!
//! A plan record keeps the layout it has always had: the name under `domain` and the settings
//! beside it (`size`, `cdap`, `mos`); [`PlanDomain::from_parts`] reads that layout back and
//! refuses a combination that does not fit, in one line naming the field.

use crate::domains::cdap::Cdap;
use crate::domains::indoor_map::Map;
use crate::domains::mos::Mos;
use crate::domains::pomdp_file::{FileModel, PomdpSpec, PomdpTables};
use crate::domains::rock_sample::RockSample;
use crate::domains::tabular::{Tabular, TabularSpec};
use crate::domains::tiger::Tiger;
use crate::error::{check_closed, check_half_open, Error, Result};
use crate::model::object::JointModel;
use crate::model::Explicit;
use serde::{Deserialize, Serialize};

/// A planning domain's name, as `--domain` and the records spell it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DomainName {
    /// Tiger.
    Tiger,
    /// Rock Sample RS(m, n).
    Rocksample,
    /// Joint Rock Sample: one check reads every rock.
    JointRocksample,
    /// Car Driving Among Pedestrians.
    Cdap,
    /// Multi-Object Search.
    Mos,
    /// A `.pomdp` file (`plan --pomdp FILE`), the whole state one object.
    Pomdp,
    /// A model of the user's own from arrays (`plan --model FILE`, Python's `TabularModel`).
    Tabular,
}

impl DomainName {
    /// The name as `--domain` spells it.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Tiger => "tiger",
            Self::Rocksample => "rocksample",
            Self::JointRocksample => "joint-rocksample",
            Self::Cdap => "cdap",
            Self::Mos => "mos",
            Self::Pomdp => "pomdp",
            Self::Tabular => "tabular",
        }
    }
}

/// CDAP's settings in a plan run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CdapSpec {
    /// Pedestrians, 1..=15.
    pub pedestrians: usize,
    /// Sensor noise at the car's column (standard deviation in cells), > 0.
    pub noise_base: f64,
    /// Its growth per column of distance, >= 0.
    pub noise_slope: f64,
}

/// MOS's settings in a plan run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MosSpec {
    /// A shipped map's name or a map file's path.
    pub map: String,
    /// Objects, 1..=16.
    pub objects: usize,
    /// The probability that an object in the sensor's fan is detected, in [0, 1].
    pub sensor_accuracy: f64,
    /// The spread of a detection's cell around the true one (cells), >= 0.
    pub sensor_sigma: f64,
}

/// A plan record's layout of its domain: the name, Rock Sample's size, CDAP's and MOS's
/// settings.
pub type DomainParts = (
    DomainName,
    Option<(usize, usize)>,
    Option<CdapSpec>,
    Option<MosSpec>,
);

/// The domain of a plan run, with its settings.
#[derive(Debug, Clone, PartialEq)]
pub enum PlanDomain {
    /// Tiger.
    Tiger,
    /// Rock Sample RS(`size`, `rocks`); `joint`: one check reads every rock. The layout is
    /// `cells` when given; otherwise the standard one for 7x8 and 11x11, and for other sizes
    /// one drawn from the run's seed.
    RockSample {
        /// Grid side.
        size: usize,
        /// Rocks.
        rocks: usize,
        /// Joint Rock Sample.
        joint: bool,
        /// The rocks' cells (column, row) in rock order, in place of the default layout.
        cells: Option<Vec<(u8, u8)>>,
    },
    /// Car Driving Among Pedestrians.
    Cdap(CdapSpec),
    /// Multi-Object Search.
    Mos(MosSpec),
    /// A `.pomdp` file.
    Pomdp(PomdpSpec),
    /// A model from arrays, held in the record.
    Tabular(Box<TabularSpec>),
}

impl PlanDomain {
    /// The domain from a record's layout: its name, and the settings that name takes (Rock
    /// Sample's `size`, CDAP's `cdap`, MOS's `mos`) and no others.
    pub fn from_parts(
        name: DomainName,
        size: Option<(usize, usize)>,
        cdap: Option<CdapSpec>,
        mos: Option<MosSpec>,
    ) -> Result<Self> {
        let is_rs = matches!(name, DomainName::Rocksample | DomainName::JointRocksample);
        if size.is_some() && !is_rs {
            return Err(Error::invalid(
                "size",
                format!(
                    "applies to rocksample and joint-rocksample, not {}",
                    name.as_str()
                ),
            ));
        }
        if cdap.is_some() != (name == DomainName::Cdap) {
            return Err(Error::invalid(
                "pedestrians",
                "apply to cdap only, and cdap needs them",
            ));
        }
        if mos.is_some() != (name == DomainName::Mos) {
            return Err(Error::invalid(
                "objects",
                "and the map apply to mos only, and mos needs them",
            ));
        }
        if name == DomainName::Pomdp {
            return Err(Error::invalid(
                "domain",
                "pomdp is read from a file: give --pomdp FILE (a record names it under pomdp)",
            ));
        }
        Ok(match (name, cdap, mos) {
            (DomainName::Tiger, ..) => Self::Tiger,
            (DomainName::Cdap, Some(c), _) => Self::Cdap(c),
            (DomainName::Mos, _, Some(m)) => Self::Mos(m),
            _ => {
                let (size, rocks) =
                    size.ok_or_else(|| Error::invalid("size", "Rock Sample needs M,N"))?;
                Self::RockSample {
                    size,
                    rocks,
                    joint: name == DomainName::JointRocksample,
                    cells: None,
                }
            }
        })
    }

    /// This domain with its rocks on `cells` (Rock Sample only, one cell per rock; `None`
    /// keeps the default layout). The cells themselves are checked by [`Self::build`].
    pub fn with_rock_cells(self, given: Option<Vec<(u8, u8)>>) -> Result<Self> {
        let Some(given) = given else {
            return Ok(self);
        };
        match self {
            Self::RockSample {
                size, rocks, joint, ..
            } if given.len() == rocks => Ok(Self::RockSample {
                size,
                rocks,
                joint,
                cells: Some(given),
            }),
            Self::RockSample { rocks, .. } => Err(Error::invalid(
                "rock cells",
                format!(
                    "lists {} cells for {rocks} rocks: allowed one cell per rock",
                    given.len()
                ),
            )),
            _ => Err(Error::invalid(
                "rock cells",
                format!(
                    "apply to rocksample and joint-rocksample, not {}",
                    self.name().as_str()
                ),
            )),
        }
    }

    /// Rock Sample's cells, when the run names them.
    pub fn rock_cells(&self) -> Option<&[(u8, u8)]> {
        match self {
            Self::RockSample { cells, .. } => cells.as_deref(),
            _ => None,
        }
    }

    /// The record's layout: the name and the settings beside it.
    pub fn parts(&self) -> DomainParts {
        (self.name(), self.size(), self.cdap(), self.mos().cloned())
    }

    /// The domain's name.
    pub fn name(&self) -> DomainName {
        match self {
            Self::Tiger => DomainName::Tiger,
            Self::RockSample { joint: false, .. } => DomainName::Rocksample,
            Self::RockSample { joint: true, .. } => DomainName::JointRocksample,
            Self::Cdap(_) => DomainName::Cdap,
            Self::Mos(_) => DomainName::Mos,
            Self::Pomdp(_) => DomainName::Pomdp,
            Self::Tabular(_) => DomainName::Tabular,
        }
    }

    /// Rock Sample's grid side and rocks.
    pub fn size(&self) -> Option<(usize, usize)> {
        match self {
            Self::RockSample { size, rocks, .. } => Some((*size, *rocks)),
            _ => None,
        }
    }

    /// CDAP's settings.
    pub fn cdap(&self) -> Option<CdapSpec> {
        match self {
            Self::Cdap(c) => Some(*c),
            _ => None,
        }
    }

    /// The number of objects (rocks, pedestrians, searched objects); `None` for Tiger, which
    /// is not object-factored.
    pub fn objects(&self) -> Option<usize> {
        match self {
            Self::Tiger => None,
            Self::RockSample { rocks, .. } => Some(*rocks),
            Self::Cdap(c) => Some(c.pedestrians),
            Self::Mos(m) => Some(m.objects),
            Self::Pomdp(_) => Some(1),
            Self::Tabular(t) => Some(t.prior.len()),
        }
    }

    /// A tabular model's arrays.
    pub fn tabular(&self) -> Option<&TabularSpec> {
        match self {
            Self::Tabular(t) => Some(t),
            _ => None,
        }
    }

    /// The `.pomdp` file's spec.
    pub fn pomdp(&self) -> Option<&PomdpSpec> {
        match self {
            Self::Pomdp(p) => Some(p),
            _ => None,
        }
    }

    /// MOS's settings.
    pub fn mos(&self) -> Option<&MosSpec> {
        match self {
            Self::Mos(m) => Some(m),
            _ => None,
        }
    }

    /// [`Self::build`] at `gamma`, or without it at the domain's own discount (a `.pomdp`
    /// file's, read once; 0.95 for the others): the model and the discount it has.
    pub fn build_at(&self, gamma: Option<f64>, seed: u64) -> Result<(PlanModel, f64)> {
        match (self, gamma) {
            (Self::Pomdp(spec), None) => {
                let t = spec.load()?;
                let g = t.discount;
                Ok((Self::file_model(t, g)?, g))
            }
            (Self::Tabular(t), None) => Ok((self.build(t.discount, seed)?, t.discount)),
            (_, g) => {
                let g = g.unwrap_or(0.95);
                Ok((self.build(g, seed)?, g))
            }
        }
    }

    /// A `.pomdp` file's model at `gamma`, which must be the file's own discount.
    fn file_model(t: PomdpTables, gamma: f64) -> Result<PlanModel> {
        own_discount("file", t.discount, gamma)?;
        Ok(PlanModel::Pomdp(Box::new(JointModel::new(
            std::sync::Arc::new(FileModel::new(t)?),
        ))))
    }

    /// The model at discount `gamma`, with its settings checked (`seed` lays out a Rock Sample
    /// of a size that has no standard layout).
    pub fn build(&self, gamma: f64, seed: u64) -> Result<PlanModel> {
        // A table's own discount may be 1 (planned to a finite depth); --gamma may not.
        match self {
            Self::Pomdp(_) | Self::Tabular(_) => check_closed("gamma", gamma, 0.0, 1.0)?,
            _ => check_half_open("gamma", gamma, 0.0, 1.0)?,
        }
        Ok(match self {
            Self::Tiger => PlanModel::Tiger(Tiger {
                gamma,
                ..Tiger::default()
            }),
            Self::RockSample {
                size,
                rocks,
                joint,
                cells,
            } => {
                let mut d = match cells {
                    Some(c) => RockSample::with_cells(*size, c, *joint)?,
                    None => RockSample::new(*size, *rocks, *joint, seed)?,
                };
                d.set_gamma(gamma)?;
                PlanModel::RockSample(Box::new(d.joint_model()))
            }
            Self::Cdap(c) => {
                let mut d = Cdap::new(c.pedestrians, c.noise_base, c.noise_slope)?;
                d.set_gamma(gamma)?;
                PlanModel::Cdap(Box::new(d.joint_model()))
            }
            Self::Mos(c) => {
                let map = Map::load(&c.map)?;
                let mut d = Mos::new(map, c.objects, c.sensor_accuracy, c.sensor_sigma)?;
                d.set_gamma(gamma)?;
                PlanModel::Mos(Box::new(d.joint_model()))
            }
            Self::Pomdp(spec) => Self::file_model(spec.load()?, gamma)?,
            Self::Tabular(t) => {
                own_discount("model", t.discount, gamma)?;
                PlanModel::Tabular(Box::new(JointModel::new(std::sync::Arc::new(
                    Tabular::new((**t).clone())?,
                ))))
            }
        })
    }
}

/// A model that states its own discount (a `.pomdp` file's, a tabular model's) runs at that
/// discount only: `gamma` must be it.
fn own_discount(what: &str, own: f64, gamma: f64) -> Result<()> {
    if own == gamma {
        return Ok(());
    }
    Err(Error::invalid(
        "gamma",
        format!("{gamma} differs from the {what}'s discount {own}: give --gamma {own} (or leave it out)"),
    ))
}

/// The model of a plan run, one variant per domain.
#[derive(Debug)]
pub enum PlanModel {
    /// Tiger.
    Tiger(Tiger),
    /// Rock Sample or Joint Rock Sample.
    RockSample(Box<JointModel<RockSample>>),
    /// CDAP.
    Cdap(Box<JointModel<Cdap>>),
    /// MOS.
    Mos(Box<JointModel<Mos>>),
    /// A `.pomdp` file.
    Pomdp(Box<JointModel<FileModel>>),
    /// A model from arrays.
    Tabular(Box<JointModel<Tabular>>),
}

impl PlanModel {
    /// UCB1's default exploration constant: the one-step reward range, but for Rock Sample
    /// the reference's `RewardRange = 20` (rocksample.cpp), a sample's -10 to +10, which
    /// leaves out the -100 of the actions that legal knowledge never offers.
    pub fn default_ucb(&self) -> f64 {
        match self {
            Self::RockSample(_) => 20.0,
            m => crate::with_plan_model!(m, |x| {
                let (lo, hi) = x.reward_bounds();
                hi - lo
            }),
        }
    }
}

/// Run `$body` with `$m` bound to a reference to the model a [`PlanModel`] holds (each arm is
/// compiled for its own model type).
#[macro_export]
macro_rules! with_plan_model {
    ($model:expr, |$m:ident| $body:expr) => {
        match $model {
            $crate::domains::spec::PlanModel::Tiger(t) => {
                let $m = t;
                $body
            }
            $crate::domains::spec::PlanModel::RockSample(b) => {
                let $m = &**b;
                $body
            }
            $crate::domains::spec::PlanModel::Cdap(b) => {
                let $m = &**b;
                $body
            }
            $crate::domains::spec::PlanModel::Mos(b) => {
                let $m = &**b;
                $body
            }
            $crate::domains::spec::PlanModel::Pomdp(b) => {
                let $m = &**b;
                $body
            }
            $crate::domains::spec::PlanModel::Tabular(b) => {
                let $m = &**b;
                $body
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_domain_takes_its_own_settings_and_no_others() {
        let cdap = CdapSpec {
            pedestrians: 2,
            noise_base: 0.5,
            noise_slope: 0.1,
        };
        let rs = PlanDomain::from_parts(DomainName::JointRocksample, Some((5, 5)), None, None);
        assert_eq!(
            rs.unwrap(),
            PlanDomain::RockSample {
                size: 5,
                rocks: 5,
                joint: true,
                cells: None
            }
        );
        let bad = [
            (DomainName::Tiger, Some((5, 5)), None, "size"),
            (DomainName::Rocksample, None, None, "size"),
            (
                DomainName::Rocksample,
                Some((5, 5)),
                Some(cdap),
                "pedestrians",
            ),
            (DomainName::Cdap, None, None, "pedestrians"),
        ];
        for (name, size, c, field) in bad {
            let e = PlanDomain::from_parts(name, size, c, None).unwrap_err();
            assert!(e.to_string().contains(field), "{name:?}: {e}");
        }
        for d in [rs_of(7, 8), PlanDomain::Tiger, PlanDomain::Cdap(cdap)] {
            let (n, s, c, m) = d.parts();
            assert_eq!(PlanDomain::from_parts(n, s, c, m).unwrap(), d);
        }
    }

    fn rs_of(size: usize, rocks: usize) -> PlanDomain {
        PlanDomain::RockSample {
            size,
            rocks,
            joint: false,
            cells: None,
        }
    }

    /// Named cells lay the rocks out, one per rock (the start, (0, 2), may hold one); a wrong
    /// count, a domain without rocks or a bad cell is refused in one line naming the rock.
    #[test]
    fn rock_cells_lay_out_the_rocks() {
        let cells = vec![(1, 0), (0, 2), (0, 4)];
        let d = rs_of(5, 3).with_rock_cells(Some(cells.clone())).unwrap();
        assert_eq!(d.rock_cells(), Some(&cells[..]));
        let PlanModel::RockSample(m) = d.build(0.95, 1).unwrap() else {
            panic!("not Rock Sample")
        };
        assert_eq!(m.domain().rocks(), &cells[..]);
        let err = |d: Result<PlanDomain>| d.and_then(|d| d.build(0.95, 1).map(|_| ())).unwrap_err();
        let e = err(rs_of(5, 2).with_rock_cells(Some(cells.clone())));
        assert!(e.to_string().contains("3 cells for 2 rocks"), "{e}");
        let e = err(PlanDomain::Tiger.with_rock_cells(Some(cells)));
        assert!(e.to_string().contains("not tiger"), "{e}");
        for (bad, why) in [
            ((5, 0), "rock 1 at (5, 0) is off the 5x5 grid"),
            ((1, 0), "rock 1 at (1, 0) holds another rock"),
        ] {
            let e = err(rs_of(5, 2).with_rock_cells(Some(vec![(1, 0), bad])));
            assert!(e.to_string().contains(why), "{e}");
        }
    }
}
