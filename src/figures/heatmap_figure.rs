//! Figures 2b and 2c: the definition, the record (with the scale summary of REPORT F4) and the drawing.

use super::*;

/// Figure 2b's or 2c's definition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeatmapDef {
    /// `fig2b` or `fig2c`.
    pub figure: String,
    /// What the figure shows.
    pub description: String,
    /// The master seed.
    pub seed: u64,
    /// The factorisation drawn.
    pub partition: String,
    /// Its factor whose training sets are drawn.
    pub factor: usize,
    /// The sibling figure's factorisation, whose values the colour scales also cover.
    pub scale_with_partition: String,
    /// Horizon.
    pub horizon: usize,
    /// Samples per action.
    pub samples_per_action: usize,
    /// Random trees per sample.
    pub trees: usize,
    /// Which instance of the seed.
    pub instance: usize,
    /// Instance generation.
    pub generation: GenParams,
    /// Horizon for `--quick`.
    pub quick_horizon: usize,
}

/// A heatmap result: the grid drawn and the sibling's grid for the shared colour scales.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeatmapRecord {
    /// Version, kind, crate version, RNG, seed.
    #[serde(flatten)]
    pub header: Header,
    /// The definition it was made from.
    pub definition: HeatmapDef,
    /// Reduced scale.
    pub quick: bool,
    /// The grid drawn.
    pub data: HeatmapData,
    /// The sibling's grid.
    pub scale_with: HeatmapData,
    /// F4's reading over many instances: the spread per unit of reward range.
    #[serde(default)]
    pub scale_summary: Option<ScaleSummary>,
}

/// Instances in [`ScaleSummary`].
pub const SCALE_SUMMARY_INSTANCES: usize = 20;

/// The mean spread of `f_pi(x)` over trees (as drawn) divided by the factor's one-step reward
/// range, for the drawn grid's model and its sibling's, on each of the first
/// [`SCALE_SUMMARY_INSTANCES`] instances of the definition's seed (REPORT F4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScaleSummary {
    /// Instances.
    pub instances: usize,
    /// The drawn grid's partition and factor.
    pub partition: Partition,
    /// The sibling's partition (factor 0).
    pub scale_with_partition: Partition,
    /// Per instance: (drawn, sibling) normalised mean spreads.
    pub per_instance: Vec<(f64, f64)>,
    /// Their means.
    pub mean: (f64, f64),
    /// Mean and standard error of the paired difference sibling - drawn.
    pub difference: (f64, f64),
    /// `difference.0 / difference.1`.
    pub z: f64,
    /// Instances where the sibling's is larger.
    pub sibling_larger: usize,
}

pub(crate) fn scale_summary(def: &HeatmapDef, horizon: usize) -> Result<ScaleSummary> {
    use crate::model::{Explicit, Factored};
    let n = def.generation.objects;
    let (part, sib) = (
        Partition::parse(&def.partition, n)?,
        Partition::parse(&def.scale_with_partition, n)?,
    );
    let insts = generate_instances(&def.generation, SCALE_SUMMARY_INSTANCES, def.seed)?;
    let per_instance = insts
        .iter()
        .map(|i| {
            let spread = |p: &Partition, factor: usize| -> Result<f64> {
                let m = std::sync::Arc::new(i.clone()).factored(p)?;
                let (lo, hi) = m.factors()[factor].reward_bounds();
                let d = heatmap_data(
                    i,
                    p,
                    factor,
                    horizon,
                    def.samples_per_action,
                    def.trees,
                    def.seed,
                )?;
                Ok(d.sd_mean() / (hi - lo))
            };
            Ok((spread(&part, def.factor)?, spread(&sib, 0)?))
        })
        .collect::<Result<Vec<(f64, f64)>>>()?;
    let k = per_instance.len() as f64;
    let mean = (
        per_instance.iter().map(|x| x.0).sum::<f64>() / k,
        per_instance.iter().map(|x| x.1).sum::<f64>() / k,
    );
    let difference = crate::stats::mean_se(per_instance.iter().map(|x| x.1 - x.0));
    Ok(ScaleSummary {
        instances: per_instance.len(),
        partition: part,
        scale_with_partition: sib,
        sibling_larger: per_instance.iter().filter(|x| x.1 > x.0).count(),
        z: difference.0 / difference.1,
        mean,
        difference,
        per_instance,
    })
}

/// Compute (or reuse) a heatmap record.
pub fn heatmap_record(name: &str, ctx: &Context) -> Result<HeatmapRecord> {
    let def: HeatmapDef = ctx.definition(name)?;
    check_name(name, &def.figure)?;
    let path = ctx.results().join(format!("{name}.json"));
    if !ctx.force && path.exists() {
        if let Ok(r) = read_json::<HeatmapRecord>(&path, "a heatmap record") {
            let same = r.definition == def && r.quick == ctx.quick && r.scale_summary.is_some();
            if same && crate::io::is_current(&path, &r) {
                return Ok(r);
            }
        }
    }
    let horizon = if ctx.quick {
        def.quick_horizon
    } else {
        def.horizon
    };
    let n = def.generation.objects;
    let inst = generate_instances(&def.generation, def.instance + 1, def.seed)?
        .pop()
        .expect("instance + 1 >= 1");
    let grid = |p: &str, factor: usize| -> Result<HeatmapData> {
        heatmap_data(
            &inst,
            &Partition::parse(p, n)?,
            factor,
            horizon,
            def.samples_per_action,
            def.trees,
            def.seed,
        )
    };
    let record = HeatmapRecord {
        header: Header::new("heatmap", 1, def.seed),
        quick: ctx.quick,
        data: grid(&def.partition, def.factor)?,
        scale_with: grid(&def.scale_with_partition, 0)?,
        scale_summary: Some(scale_summary(&def, horizon)?),
        definition: def,
    };
    write_json_atomic(&path, &record)?;
    Ok(record)
}

/// Draw Figure 2b/2c from a heatmap record.
pub fn draw_heatmap(r: &HeatmapRecord, stem: &Path) -> Result<(PathBuf, PathBuf)> {
    let d = &r.data;
    let kind = if d.partition.len() == 1 {
        "unfactored".to_string()
    } else if d.partition.len() == d.partition.objects() {
        "fully factored".to_string()
    } else {
        format!("|C| = {}", d.partition.len())
    };
    let title = format!(
        "f_pi(x) at H = {}, {kind} model ({}), factor {}: {} samples per action, {} random trees",
        d.horizon, d.partition, d.factor, d.samples_per_action, d.trees
    );
    render(
        &Heatmap {
            title,
            data: d,
            scale_with: vec![&r.scale_with],
        },
        stem,
    )
}
