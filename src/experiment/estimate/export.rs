//! `--export-samples`: the training sets of a run, written for another tool.

use super::*;

/// The training sets of every unit, for `--export-samples`: regenerated from the seed, so they
/// are exactly those the estimates used.
#[derive(Debug, Serialize)]
pub struct SampleExport {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// The parameters.
    pub params: EstimateParams,
    /// The instances.
    pub instances: Vec<DomainSpec>,
    /// One entry per unit.
    pub units: Vec<ExportUnit>,
}

/// The training sets of one unit.
#[derive(Debug, Serialize)]
pub struct ExportUnit {
    /// Instance index.
    pub instance: usize,
    /// The factorisation.
    pub partition: Partition,
    /// `H`.
    pub horizon: usize,
    /// One per `(factor, action)`; each sample's state lists the factor's objects in group order.
    pub training_sets: Vec<serde_json::Value>,
}

/// Build the sample export of a run.
pub fn export_samples(
    params: &Checked<EstimateParams>,
    instances: &[DomainSpec],
    seed: u64,
) -> Result<SampleExport> {
    let mut units = Vec::new();
    for (i, spec) in instances.iter().enumerate() {
        with_domain!(spec, |d| export_instance(params, &d, i, seed, &mut units))?;
    }
    Ok(SampleExport {
        header: Header::new("samples", SCHEMA_VERSION, seed),
        params: (**params).clone(),
        instances: instances.to_vec(),
        units,
    })
}

pub(crate) fn export_instance<D: ObjectDomain>(
    params: &Checked<EstimateParams>,
    domain: &Arc<D>,
    i: usize,
    seed: u64,
    units: &mut Vec<ExportUnit>,
) -> Result<()> {
    for p in &params.partitions {
        let model = Factorisation::new(domain.clone(), p, params.reward_scale)?;
        for &h in &params.horizons {
            let mut sets = Vec::new();
            for (fi, f) in model.factors().iter().enumerate() {
                for a in 0..f.num_actions() {
                    let ts = training_set_for(f, seed, params.samples, &coords(i, p, h, fi, a));
                    sets.push(serde_json::to_value(&ts).map_err(|e| {
                        Error::invalid(
                            "export_samples",
                            format!("cannot write a training set: {e}"),
                        )
                    })?);
                }
            }
            units.push(ExportUnit {
                instance: i,
                partition: p.clone(),
                horizon: h,
                training_sets: sets,
            });
        }
    }
    Ok(())
}
