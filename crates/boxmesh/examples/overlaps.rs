//! Lists the panels of GarmentCode specifications that start overlapping in one plane, and the
//! layer the box mesh moves them to (see `layers`):
//!
//! cargo run --release -p garmentgen-boxmesh --example overlaps -- spec.json...

use garmentgen_boxmesh::{box_mesh, BoxMeshParams};
use garmentgen_pattern::Specification;

fn main() -> anyhow::Result<()> {
    for path in std::env::args().skip(1) {
        let text = std::fs::read_to_string(&path)?;
        let spec = Specification::from_json(&text)?;
        let order = spec.panel_order();
        match box_mesh(&spec, &BoxMeshParams::default()) {
            Ok(m) => {
                let pairs: Vec<String> = m
                    .layered
                    .iter()
                    .map(|o| format!("{}>{} {:.0}", order[o.upper], order[o.lower], o.area_cm2))
                    .collect();
                println!("{path}\t{}\t{}", m.layered.len(), pairs.join(", "));
            }
            Err(e) => println!("{path}\terror\t{e}"),
        }
    }
    Ok(())
}
