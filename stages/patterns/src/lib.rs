//! The patterns stage: each sample is one design drawn from GarmentCode's design space
//! (GarmentCodeData's sampler: defaults with their probability, else uniform), rejected and
//! redrawn until it passes GarmentCodeData's checks, and fitted to the neutral (mean) body and to
//! one random body of the dataset: the garment programs rerun with each body's measurements.

use anyhow::{bail, Context};
use garmentgen_boxmesh::{box_mesh, BoxMeshParams};
use garmentgen_core::stage::{
    sample_seed, FileSpec, OutputFile, PlanContext, SampleContext, SampleOutput, SamplePlan,
    SampleRef, Stage, TableSpec,
};
use garmentgen_core::table::{ColumnSpec, ColumnType as T, Row, Value};
use garmentgen_design::{BodyParams, DesignSpace, Kind, Value as DValue};
use garmentgen_garmentcode::sampling::{garment_type, sample_valid_checked, Fitted, Reject};
use garmentgen_pattern::geometry::{outline, signed_area};
use garmentgen_pattern::Specification;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// GarmentCodeData's default design space (data/design_space/default.yaml).
pub const DEFAULT_SPACE: &str = include_str!("../../../data/design_space/default.yaml");

/// `[stages.patterns]` in pipeline.toml.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PatternsParams {
    /// "embedded" (GarmentCodeData's default space) or a design-space YAML in GarmentCode's
    /// format, relative to pipeline.toml.
    pub design_space: String,
    /// Designs drawn per sample before it is recorded as failed (GarmentCodeData: 100).
    pub max_attempts: usize,
    /// Resolution of the pattern drawings.
    pub png_px_per_cm: f64,
    /// Both fitted patterns of a design must be ones the box mesh can be made from at this
    /// edge length (cm; outlines sampled and seams joined as the meshes stage does, without
    /// refining the triangles), else the design is drawn again; 0 turns the check off. Keep it
    /// equal to `stages.meshes.resolution_cm`.
    pub mesh_check_resolution_cm: f64,
}

impl Default for PatternsParams {
    fn default() -> Self {
        Self {
            design_space: "embedded".into(),
            max_attempts: 100,
            png_px_per_cm: 3.0,
            mesh_check_resolution_cm: 1.0,
        }
    }
}

pub struct PatternsStage {
    params: PatternsParams,
    space: DesignSpace,
    /// Column names of the rejection counts and of the design parameters (made once: the
    /// table's column names are static strings).
    reject_columns: Vec<&'static str>,
    design_columns: Vec<&'static str>,
    /// The design space file's text, hashed into every sample's fingerprint.
    space_text: String,
}

impl PatternsStage {
    pub fn new(params: PatternsParams, base: &Path) -> anyhow::Result<Self> {
        use garmentgen_core::params::{check_positive, check_range};
        check_range(
            "stages.patterns.max_attempts",
            params.max_attempts as f64,
            1.0..=100_000.0,
            "designs drawn per sample",
        )?;
        check_positive(
            "stages.patterns.png_px_per_cm",
            params.png_px_per_cm,
            50.0,
            "pixels per cm of pattern",
        )?;
        let r = params.mesh_check_resolution_cm;
        if !(r == 0.0 || (0.1..=20.0).contains(&r)) {
            bail!("stages.patterns.mesh_check_resolution_cm: {r} is neither 0 (off) nor within 0.1-20 cm");
        }
        let (text, name) = if params.design_space == "embedded" {
            (
                DEFAULT_SPACE.to_string(),
                "data/design_space/default.yaml".to_string(),
            )
        } else {
            let path = base.join(&params.design_space);
            (
                std::fs::read_to_string(&path)
                    .with_context(|| format!("stages.patterns.design_space: {}", path.display()))?,
                path.display().to_string(),
            )
        };
        let space = DesignSpace::from_yaml(&text, &name)?;
        let leak = |s: String| -> &'static str { Box::leak(s.into_boxed_str()) };
        Ok(Self {
            params,
            reject_columns: Reject::ALL
                .iter()
                .map(|r| leak(format!("rejected_{r}")))
                .collect(),
            design_columns: space
                .leaves
                .iter()
                .map(|l| leak(format!("design.{}", l.path)))
                .collect(),
            space,
            space_text: text,
        })
    }
}

/// Total panel area of a specification (cm², from the exact edge curves); a panel whose
/// outline cannot be traced is an error naming it, never a panel of no area.
fn area(spec: &Specification) -> anyhow::Result<f64> {
    let mut total = 0.0;
    for (name, panel) in &spec.pattern.panels {
        let o = outline(name, panel, 32).with_context(|| format!("the area of panel {name}"))?;
        total += signed_area(&o).abs();
    }
    Ok(total)
}

fn body(ctx: &SampleContext, sample: &str) -> anyhow::Result<BodyParams> {
    let path = ctx.input_file(
        &SampleRef {
            stage: "measurements".into(),
            sample: sample.into(),
        },
        "measurements.yaml",
    );
    let text = std::fs::read_to_string(&path).with_context(|| path.display().to_string())?;
    Ok(BodyParams::from_yaml(&text, &path.display().to_string())?)
}

fn design_column(kind: Kind) -> T {
    match kind {
        Kind::Float => T::F64,
        Kind::Int => T::I64,
        Kind::Bool => T::Bool,
        Kind::Select | Kind::SelectNull => T::Str,
    }
}

impl Stage for PatternsStage {
    fn name(&self) -> &'static str {
        "patterns"
    }
    fn code_version(&self) -> &'static str {
        "patterns-5"
    }
    fn inputs(&self) -> &'static [&'static str] {
        &["measurements"]
    }
    fn params(&self) -> serde_json::Value {
        json!({
            "design_space": garmentgen_core::artifact::hash_bytes(self.space_text.as_bytes()),
            "max_attempts": self.params.max_attempts,
            "png_px_per_cm": self.params.png_px_per_cm,
            "mesh_check_resolution_cm": self.params.mesh_check_resolution_cm,
        })
    }
    fn table(&self) -> TableSpec {
        let mut columns = vec![
            ColumnSpec::new("sample_id", T::Str, "", "design id"),
            ColumnSpec::new(
                "garment_type",
                T::Str,
                "",
                "GarmentCodeData's type: upper_garment, dress, jumpsuit, skirt or pants",
            ),
            ColumnSpec::new(
                "upper",
                T::Str,
                "",
                "upper garment class (Shirt, FittedShirt) or null",
            ),
            ColumnSpec::new(
                "waistband",
                T::Str,
                "",
                "waistband class (StraightWB, FittedWB) or null",
            ),
            ColumnSpec::new("bottom", T::Str, "", "lower garment class or null"),
            ColumnSpec::new(
                "random_body",
                T::Str,
                "",
                "the measurements sample the second fit was made for",
            ),
            ColumnSpec::new(
                "panels",
                T::I64,
                "",
                "panel count (the same on both bodies)",
            ),
            ColumnSpec::new("stitches", T::I64, "", "stitch count on the neutral body"),
            ColumnSpec::new(
                "area_mean_cm2",
                T::F64,
                "cm²",
                "total panel area fitted to the neutral body",
            ),
            ColumnSpec::new(
                "area_random_cm2",
                T::F64,
                "cm²",
                "total panel area fitted to the random body",
            ),
            ColumnSpec::new(
                "length_mean_cm",
                T::F64,
                "cm",
                "GarmentCode's total length on the neutral body (checked against the floor)",
            ),
            ColumnSpec::new(
                "length_random_cm",
                T::F64,
                "cm",
                "the same on the random body",
            ),
            ColumnSpec::new(
                "attempts",
                T::I64,
                "",
                "designs drawn until this one passed",
            ),
        ];
        for &name in &self.reject_columns {
            columns.push(ColumnSpec::new(
                name,
                T::I64,
                "",
                "designs drawn for this sample and rejected for this reason",
            ));
        }
        for (&name, leaf) in self.design_columns.iter().zip(&self.space.leaves) {
            columns.push(ColumnSpec::new(
                name,
                design_column(leaf.kind),
                "",
                "design parameter (GarmentCode's design space)",
            ));
        }
        TableSpec {
            file: "designs.parquet",
            columns,
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        vec![
            FileSpec { name: "design_params.yaml", doc: "the design: GarmentCode's design-space YAML with the drawn values as `v`, full precision" },
            FileSpec { name: "bodies.json", doc: "the bodies the two fits were made for: `{\"mean\": \"mean\", \"random\": <bodies sample id>}`" },
            FileSpec { name: "specification_mean.json", doc: "the sewing pattern fitted to the neutral body (GarmentCode's specification JSON, cm)" },
            FileSpec { name: "specification_random.json", doc: "the sewing pattern fitted to the random body" },
            FileSpec { name: "pattern_mean.svg", doc: "the neutral-body pattern drawn flat, with panel names" },
            FileSpec { name: "pattern_mean.png", doc: "the same as an image (png_px_per_cm), without text" },
            FileSpec { name: "pattern_random.svg", doc: "the random-body pattern drawn flat" },
            FileSpec { name: "pattern_random.png", doc: "the same as an image" },
        ]
    }
    fn plan(&self, ctx: &PlanContext) -> anyhow::Result<Vec<SamplePlan>> {
        let available = (ctx.upstream_samples)("measurements");
        if !available.iter().any(|b| b == "mean") {
            return Ok(Vec::new()); // waits for the neutral body
        }
        let slots: Vec<String> = (ctx.upstream_planned)("measurements")
            .into_iter()
            .filter(|b| b != "mean")
            .collect();
        let available: BTreeSet<String> = available.into_iter().collect();
        Ok((0..ctx.dataset_size)
            .map(|i| {
                let id = format!("design_{i:05}");
                let seed = sample_seed(ctx.seed, "patterns", &id);
                let random = random_body_of(i, &id, &slots, &available);
                let mut inputs = vec![SampleRef {
                    stage: "measurements".into(),
                    sample: "mean".into(),
                }];
                if random != "mean" {
                    inputs.push(SampleRef {
                        stage: "measurements".into(),
                        sample: random.clone(),
                    });
                }
                SamplePlan {
                    id,
                    inputs,
                    params: json!({"seed": seed, "random_body": random}),
                }
            })
            .collect())
    }
    fn run_sample(&self, sample: &SamplePlan, ctx: &SampleContext) -> anyhow::Result<SampleOutput> {
        let seed = sample.params["seed"].as_u64().context("seed")?;
        let random = sample.params["random_body"]
            .as_str()
            .context("random_body")?
            .to_string();
        let neutral = body(ctx, "mean")?;
        let other = if random == "mean" {
            neutral.clone()
        } else {
            body(ctx, &random)?
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let resolution = self.params.mesh_check_resolution_cm;
        let meshable = |spec: &Specification| -> Result<(), String> {
            if resolution == 0.0 {
                return Ok(());
            }
            let params = BoxMeshParams {
                resolution_cm: resolution,
                refine: false,
                ..BoxMeshParams::default()
            };
            box_mesh(spec, &params)
                .map(|_| ())
                .map_err(|e| format!("box mesh: {e}"))
        };
        let result = sample_valid_checked(
            &self.space,
            &neutral,
            &other,
            &mut rng,
            self.params.max_attempts,
            &meshable,
        )
        .map_err(|e| anyhow::anyhow!("{e}"))?;
        let Some(acc) = result.accepted else {
            bail!(
                "no valid design in {} attempts: {:?}{}",
                result.attempts,
                result.rejections,
                result
                    .last_error
                    .map(|e| format!("; last error: {e}"))
                    .unwrap_or_default()
            );
        };
        let d = &acc.design;
        let mut files = vec![
            OutputFile {
                name: "design_params.yaml".into(),
                bytes: self.space.to_yaml(Some(d)).into_bytes(),
            },
            OutputFile {
                name: "bodies.json".into(),
                bytes: serde_json::to_vec_pretty(&json!({"mean": "mean", "random": random}))?,
            },
        ];
        for (tag, fitted) in [("mean", &acc.neutral), ("random", &acc.other)] {
            let Fitted { spec, .. } = fitted;
            files.push(OutputFile {
                name: format!("specification_{tag}.json"),
                bytes: spec.to_json().into_bytes(),
            });
            files.push(OutputFile {
                name: format!("pattern_{tag}.svg"),
                bytes: garmentgen_pattern::draw::svg(spec)?.into_bytes(),
            });
            files.push(OutputFile {
                name: format!("pattern_{tag}.png"),
                bytes: garmentgen_pattern::draw::png(spec, self.params.png_px_per_cm)?,
            });
        }
        let mut row = Row::new();
        let s = |v: Option<&str>| v.map_or(Value::Null, |x| Value::Str(x.into()));
        row.insert("sample_id".into(), Value::Str(sample.id.clone()));
        row.insert("garment_type".into(), Value::Str(garment_type(d)?.into()));
        row.insert("upper".into(), s(d.class("meta.upper")?));
        row.insert("waistband".into(), s(d.class("meta.wb")?));
        row.insert("bottom".into(), s(d.class("meta.bottom")?));
        row.insert("random_body".into(), Value::Str(random.clone()));
        row.insert(
            "panels".into(),
            Value::I64(acc.neutral.spec.pattern.panels.len() as i64),
        );
        row.insert(
            "stitches".into(),
            Value::I64(acc.neutral.spec.pattern.stitches.len() as i64),
        );
        row.insert(
            "area_mean_cm2".into(),
            Value::F64(area(&acc.neutral.spec).context("the neutral body's pattern")?),
        );
        row.insert(
            "area_random_cm2".into(),
            Value::F64(area(&acc.other.spec).context("the random body's pattern")?),
        );
        row.insert("length_mean_cm".into(), Value::F64(acc.neutral.length));
        row.insert("length_random_cm".into(), Value::F64(acc.other.length));
        row.insert("attempts".into(), Value::I64(result.attempts as i64));
        for r in Reject::ALL {
            let n = result.rejections.get(r).copied().unwrap_or(0);
            row.insert(format!("rejected_{r}"), Value::I64(n as i64));
        }
        for leaf in &self.space.leaves {
            let v = d.get(&leaf.path).cloned().unwrap_or(DValue::Null);
            // a value of the wrong kind is a defect of the sampler: said, not written as 0
            let wrong = |v: &DValue| {
                anyhow::anyhow!(
                    "design {}: `{}` is a {:?} parameter but was drawn as {}",
                    sample.id,
                    leaf.path,
                    leaf.kind,
                    v.to_yaml()
                )
            };
            let cell = match (leaf.kind, &v) {
                (_, DValue::Null) => Value::Null,
                (Kind::Float, v) => Value::F64(v.as_f64().ok_or_else(|| wrong(v))?),
                (Kind::Int, v) => Value::I64(v.as_f64().ok_or_else(|| wrong(v))? as i64),
                (Kind::Bool, v) => Value::Bool(v.as_bool().ok_or_else(|| wrong(v))?),
                (_, v) => Value::Str(match v {
                    DValue::Str(s) => s.clone(),
                    other => other.to_yaml(),
                }),
            };
            row.insert(format!("design.{}", leaf.path), cell);
        }
        Ok(SampleOutput {
            files,
            row,
            ..Default::default()
        })
    }
}

/// The resolved design-space file, for messages.
pub fn design_space_path(params: &PatternsParams, base: &Path) -> Option<PathBuf> {
    (params.design_space != "embedded").then(|| base.join(&params.design_space))
}

/// The second body of design `index` (`id`): a function of the design and the planned bodies
/// alone, so that growing the dataset moves no design and a failed body moves only its own.
///
/// - Design i takes the i-th planned body (`slots`, in the bodies' plan order, the neutral body
///   left out): with sampled bodies, design_0000i is fitted to body 0000i, and every body gets
///   one design. Growing `dataset.size` adds bodies and designs at the end, so no existing pair
///   changes.
/// - Designs beyond the bodies (imported bodies, fewer than the designs) take the winner of a
///   rendezvous hash over the planned bodies: a new body takes over only the designs it wins.
/// - When that body is not available (it failed, or its measurements did), the design takes
///   the rendezvous winner among the available bodies, until its own body is back; with no
///   other body available, the neutral one.
pub fn random_body_of(
    index: usize,
    id: &str,
    slots: &[String],
    available: &BTreeSet<String>,
) -> String {
    // the weight of a body for this design: a 64-bit mix, cheap enough to run over every
    // body for every design (a plan of 10^5 designs over 10^3 bodies)
    let design_key = fnv1a(id.as_bytes());
    let rendezvous = |candidates: &mut dyn Iterator<Item = &String>| -> Option<String> {
        candidates
            .map(|b| {
                (
                    splitmix64(design_key ^ fnv1a(b.as_bytes()).rotate_left(29)),
                    b,
                )
            })
            .max()
            .map(|(_, b)| b.clone())
    };
    let own = match slots.get(index) {
        Some(b) => Some(b.clone()),
        None => rendezvous(&mut slots.iter()),
    };
    match own {
        Some(b) if available.contains(&b) => b,
        _ => rendezvous(&mut slots.iter().filter(|b| available.contains(*b)))
            .unwrap_or_else(|| "mean".to_string()),
    }
}

/// FNV-1a, 64 bits.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// SplitMix64's finaliser: every input bit moves every output bit.
fn splitmix64(mut x: u64) -> u64 {
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ids(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("{i:05}")).collect()
    }

    fn assign(designs: usize, slots: &[String], available: &BTreeSet<String>) -> Vec<String> {
        (0..designs)
            .map(|i| random_body_of(i, &format!("design_{i:05}"), slots, available))
            .collect()
    }

    #[test]
    fn growing_the_dataset_moves_no_design() {
        let small = ids(5);
        let large = ids(20);
        let before = assign(5, &small, &small.iter().cloned().collect());
        let after = assign(20, &large, &large.iter().cloned().collect());
        assert_eq!(before[..], after[..5]);
        // every sampled body gets one design
        let distinct: BTreeSet<&String> = after.iter().collect();
        assert_eq!(distinct.len(), 20);
    }

    #[test]
    fn a_failed_body_moves_only_its_own_design() {
        let slots = ids(10);
        let all: BTreeSet<String> = slots.iter().cloned().collect();
        let mut without = all.clone();
        without.remove("00003");
        let ok = assign(10, &slots, &all);
        let failed = assign(10, &slots, &without);
        for i in 0..10 {
            if i == 3 {
                assert_ne!(failed[i], "00003");
                assert!(without.contains(&failed[i]), "{}", failed[i]);
            } else {
                assert_eq!(ok[i], failed[i], "design {i}");
            }
        }
        // no body left but the neutral one
        assert_eq!(assign(2, &slots, &BTreeSet::new()), vec!["mean", "mean"]);
    }

    #[test]
    fn a_new_imported_body_takes_only_the_designs_it_wins() {
        let three: Vec<String> = ["scan_a", "scan_b", "scan_c"].map(String::from).to_vec();
        let mut four = three.clone();
        four.push("scan_d".into());
        let before = assign(200, &three, &three.iter().cloned().collect());
        let after = assign(200, &four, &four.iter().cloned().collect());
        let mut moved = 0;
        for i in 0..200 {
            if before[i] != after[i] {
                assert!(
                    i == 3 || after[i] == "scan_d",
                    "design {i}: {} -> {}",
                    before[i],
                    after[i]
                );
                moved += 1;
            }
        }
        // about a quarter of the designs beyond the bodies, not all of them
        assert!((25..=80).contains(&moved), "{moved} of 200 moved");
    }
}
