//! A box mesh embedded in a coarser one of the same pattern: every vertex gets a coarse face and
//! convex weights, and the coarse mesh's own flat placement carried over by them gives back the
//! fine mesh's placement wherever the panels lie flat (away from the seams, which the box mesh
//! places half way between panels).

use garmentgen_boxmesh::embed::{carry_over, embed};
use garmentgen_boxmesh::{box_mesh, BoxMeshParams};
use garmentgen_pattern::Specification;

/// A pattern of the real-garment benchmark's set (data/bench/garments).
fn pattern(name: &str) -> Specification {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/bench/garments/");
    let text = std::fs::read_to_string(format!("{path}{name}.json")).unwrap();
    let g: serde_json::Value = serde_json::from_str(&text).unwrap();
    Specification::from_json(&g["specification"].to_string()).unwrap()
}

#[test]
fn a_box_mesh_embeds_in_a_coarser_one() {
    for name in [
        "design_00252_random",
        "design_00005_mean",
        "design_00225_mean",
    ] {
        let spec = pattern(name);
        let fine = box_mesh(&spec, &BoxMeshParams::default()).unwrap();
        let coarse = box_mesh(
            &spec,
            &BoxMeshParams {
                resolution_cm: 2.0,
                ..BoxMeshParams::default()
            },
        )
        .unwrap();
        assert!(coarse.positions.len() * 3 < fine.positions.len(), "{name}");
        let e = embed(&fine, &coarse).unwrap();
        assert_eq!(e.len(), fine.positions.len());
        for (v, x) in e.iter().enumerate() {
            let sum: f32 = x.weights.iter().sum();
            assert!(
                x.weights.iter().all(|&w| (0.0..=1.0).contains(&w)) && (sum - 1.0).abs() < 1e-5,
                "{name} vertex {v}: {x:?}"
            );
            // a vertex inside a panel lies in a coarse face of that panel
            if !fine.vertex_on_seam[v] {
                assert_eq!(
                    coarse.face_panel[x.face as usize], fine.vertex_panel[v],
                    "{name} vertex {v}"
                );
            }
        }
        let coarse_x: Vec<[f32; 3]> = coarse
            .positions
            .iter()
            .map(|p| p.map(|c| c as f32))
            .collect();
        let carried = carry_over(&e, &coarse.faces, &coarse_x);
        // away from the seams and from layered panels the placement is one rigid map per
        // panel, which barycentric weights carry exactly
        let layered: std::collections::BTreeSet<usize> = fine
            .layered
            .iter()
            .flat_map(|o| [o.upper, o.lower])
            .collect();
        let (mut checked, mut worst, mut worst_outline) = (0, 0.0f32, 0.0f32);
        for (v, x) in e.iter().enumerate() {
            let f = coarse.faces[x.face as usize];
            if fine.vertex_on_seam[v]
                || f.iter().any(|&c| coarse.vertex_on_seam[c as usize])
                || layered.contains(&(fine.vertex_panel[v] as usize))
            {
                continue;
            }
            let p = fine.positions[v].map(|c| c as f32);
            let d = (0..3)
                .map(|k| (p[k] - carried[v][k]).powi(2))
                .sum::<f32>()
                .sqrt();
            // a vertex on a curved free edge (a hem) lies outside the coarse outline's chord
            // and takes its nearest point on it (one weight 0): off by the chord's sagitta
            let on_outline = x.weights.contains(&0.0);
            if on_outline {
                worst_outline = worst_outline.max(d);
            } else {
                worst = worst.max(d);
            }
            checked += 1;
        }
        assert!(
            checked * 2 > fine.positions.len(),
            "{name}: only {checked} checked"
        );
        assert!(worst < 1e-3, "{name}: {worst} cm inside the coarse faces");
        assert!(
            worst_outline < 0.1,
            "{name}: {worst_outline} cm on the outline"
        );
    }
}
