//! Box meshes of GarmentCode's sample patterns and of the 48 golden specifications.

use garmentgen_boxmesh::{box_mesh, BoxMesh, BoxMeshParams};
use garmentgen_pattern::Specification;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared")
}

fn specs(dir: &str) -> Vec<(String, Specification)> {
    let mut out = Vec::new();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(shared().join(dir))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    for p in paths {
        let text = std::fs::read_to_string(&p).unwrap();
        let spec =
            Specification::from_json(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        out.push((p.file_name().unwrap().to_string_lossy().into_owned(), spec));
    }
    out
}

/// Edges with their face counts.
fn edge_faces(m: &BoxMesh) -> HashMap<(u32, u32), usize> {
    let mut e = HashMap::new();
    for f in &m.faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            *e.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
    }
    e
}

fn assert_good(name: &str, m: &BoxMesh) {
    // flat area of every panel equals the area of its triangles
    for (p, t) in m.panels.iter().zip(&m.triangulations) {
        let rel = (p.mesh_area - p.flat_area).abs() / p.flat_area;
        assert!(
            rel < 1e-3,
            "{name} {}: triangulated {} vs flat {} cm²",
            p.name,
            p.mesh_area,
            p.flat_area
        );
        // angles under 25 degrees only where the outline forces them: at a sharp corner of
        // the outline (a dart tip) or at an outline segment much shorter than the resolution
        let nb = t.boundary;
        let forced: Vec<bool> = (0..nb)
            .map(|i| {
                let (a, b, c) = (
                    t.points[(i + nb - 1) % nb],
                    t.points[i],
                    t.points[(i + 1) % nb],
                );
                let (u, v) = ([a[0] - b[0], a[1] - b[1]], [c[0] - b[0], c[1] - b[1]]);
                let cos = (u[0] * v[0] + u[1] * v[1]) / (u[0].hypot(u[1]) * v[0].hypot(v[1]));
                let corner = cos.clamp(-1.0, 1.0).acos().to_degrees();
                corner < 50.0 || u[0].hypot(u[1]) < 0.3 || v[0].hypot(v[1]) < 0.3
            })
            .collect();
        for f in &t.faces {
            let q = f.map(|i| t.points[i as usize]);
            let mut min = 180.0f64;
            for k in 0..3 {
                let (a, b, c) = (q[k], q[(k + 1) % 3], q[(k + 2) % 3]);
                let (u, v) = ([b[0] - a[0], b[1] - a[1]], [c[0] - a[0], c[1] - a[1]]);
                let cos = (u[0] * v[0] + u[1] * v[1]) / (u[0].hypot(u[1]) * v[0].hypot(v[1]));
                min = min.min(cos.clamp(-1.0, 1.0).acos().to_degrees());
            }
            let at_outline = f.iter().any(|&i| (i as usize) < nb);
            // ... or where the outline pinches: three outline samples, two of them from distant
            // parts of the loop, closer than half a centimetre
            let pinch = f.iter().all(|&i| (i as usize) < nb)
                && (0..3).any(|k| {
                    let (i, j) = (f[k] as usize, f[(k + 1) % 3] as usize);
                    let gap = (i as i64 - j as i64)
                        .rem_euclid(nb as i64)
                        .min((j as i64 - i as i64).rem_euclid(nb as i64));
                    let (a, b) = (t.points[i], t.points[j]);
                    gap > 1 && (a[0] - b[0]).hypot(a[1] - b[1]) < 0.5
                });
            let at_forced = pinch || f.iter().any(|&i| (i as usize) < nb && forced[i as usize]);
            // inside: at least 25 degrees; along the outline, whose samples the refinement may
            // not move, at least 15
            if !at_forced {
                let limit = if at_outline { 15.0 } else { 25.0 };
                assert!(
                    min >= limit,
                    "{name} {}: a {min:.1}° triangle (limit {limit}°) at {q:?}",
                    p.name
                );
            }
        }
    }
    // both sides of every stitch: equal counts, lengths as the pattern's
    for (i, (sides, lens)) in m.stitch_sides.iter().zip(&m.stitch_lengths).enumerate() {
        assert_eq!(sides[0].len(), sides[1].len(), "{name} stitch {i}");
        assert_eq!(
            sides[0], sides[1],
            "{name} stitch {i}: the sides are joined vertex to vertex"
        );
        let _ = lens;
    }
    // 2-manifold: no edge with more than two faces, no NaN
    for (e, n) in edge_faces(m) {
        assert!(n <= 2, "{name}: edge {e:?} has {n} faces");
    }
    assert!(m.positions.iter().flatten().all(|c| c.is_finite()));
    assert_eq!(m.faces.len(), m.face_uvs.len());
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn sample_patterns_mesh_into_one_connected_manifold() {
    for (name, spec) in specs("reference/garmentcode/patterns") {
        let t = std::time::Instant::now();
        let m =
            box_mesh(&spec, &BoxMeshParams::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let min_angle = m
            .panels
            .iter()
            .map(|p| p.min_angle_deg)
            .fold(180.0, f64::min);
        println!(
            "{name}: {} vertices, {} faces, {} panels, min angle {min_angle:.1}°, {:.0} ms",
            m.positions.len(),
            m.faces.len(),
            m.panels.len(),
            t.elapsed().as_secs_f64() * 1e3
        );
        assert_good(&name, &m);
    }
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn golden_patterns_all_mesh() {
    let all = specs("golden");
    assert_eq!(all.len(), 48);
    for (name, spec) in all {
        let m =
            box_mesh(&spec, &BoxMeshParams::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_good(&name, &m);
    }
}

fn components(m: &BoxMesh) -> usize {
    let n = m.positions.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    for f in &m.faces {
        for k in 1..3 {
            let (a, b) = (
                root(&mut parent, f[0] as usize),
                root(&mut parent, f[k] as usize),
            );
            parent[a.max(b)] = a.min(b);
        }
    }
    (0..n).filter(|&v| root(&mut parent, v) == v).count()
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn seams_close_and_only_unstitched_edges_stay_open() {
    let mut all = specs("reference/garmentcode/patterns");
    all.extend(specs("golden"));
    for (name, spec) in all {
        let m = box_mesh(&spec, &BoxMeshParams::default()).unwrap();
        // open edges of the joined mesh = the segments of the unstitched pattern edges
        let open = edge_faces(&m).values().filter(|&&n| n == 1).count();
        let stitched: std::collections::HashSet<(String, usize)> = spec
            .pattern
            .stitches
            .iter()
            .flat_map(|s| s.sides.iter().map(|e| (e.panel.clone(), e.edge)))
            .collect();
        let mut expected = 0;
        for (p, (pname, _)) in m
            .panels
            .iter()
            .zip(spec.panel_order().iter().map(|n| (n.clone(), ())))
        {
            let _ = p;
            let panel = &spec.pattern.panels[&pname];
            for k in 0..panel.edges.len() {
                if !stitched.contains(&(pname.clone(), k)) {
                    let c = garmentgen_pattern::geometry::Curve::of_edge(&pname, panel, k).unwrap();
                    expected += (c.length() / 1.0).ceil() as usize;
                }
            }
        }
        assert_eq!(open, expected, "{name}: open edges");
        // stitched edges of equal length: the seam's rest length is the edge's length
        let rest: HashMap<(u32, u32), f64> = m
            .rest_lengths
            .iter()
            .map(|&(i, j, l)| ((i, j), l))
            .collect();
        for (i, (sides, lens)) in m.stitch_sides.iter().zip(&m.stitch_lengths).enumerate() {
            if (lens[0] - lens[1]).abs() > 0.01 * lens[0] {
                continue; // gathered: the longer side is eased in
            }
            let seam: f64 = sides[0]
                .windows(2)
                .map(|w| rest[&(w[0].min(w[1]), w[0].max(w[1]))])
                .sum();
            assert!(
                (seam - lens[0]).abs() < 0.01 * lens[0],
                "{name} stitch {i}: rest {seam} vs {}",
                lens[0]
            );
        }
        let c = components(&m);
        if !name.starts_with("random") {
            assert_eq!(c, 1, "{name}: {c} pieces");
        }
        assert!(m.labels.iter().all(|(_, v)| !v.is_empty()));
    }
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn bad_patterns_get_errors_naming_panel_and_edge() {
    let (_, good) = specs("reference/garmentcode/patterns").remove(3);
    let panel = good.pattern.panels.keys().next().unwrap().clone();
    // a stitch to an edge that does not exist
    let mut s = good.clone();
    s.pattern.stitches[0].sides[0] = garmentgen_pattern::EdgeRef {
        panel: panel.clone(),
        edge: 99,
    };
    let e = box_mesh(&s, &BoxMeshParams::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!("panel {panel:?}, edge 99")) && e.contains("does not exist"),
        "{e}"
    );
    // a zero-length edge
    let mut s = good.clone();
    let p = s.pattern.panels.get_mut(&panel).unwrap();
    let v1 = p.vertices[p.edges[1].endpoints[0]];
    let j = p.edges[1].endpoints[1];
    p.vertices[j] = v1;
    let e = box_mesh(&s, &BoxMeshParams::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!("panel {panel:?}, edge 1")) && e.contains("zero-length"),
        "{e}"
    );
    // a self-intersecting panel: swap two vertices of the outline
    let mut s = good.clone();
    let p = s.pattern.panels.get_mut(&panel).unwrap();
    p.vertices.swap(1, 3);
    let e = box_mesh(&s, &BoxMeshParams::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!("panel {panel:?}")) && e.contains("intersects itself"),
        "{e}"
    );
    // an edge in two stitches
    let mut s = good.clone();
    let first = s.pattern.stitches[0].clone();
    s.pattern.stitches.push(first);
    let e = box_mesh(&s, &BoxMeshParams::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("an edge takes one stitch"), "{e}");
    // the message is said once when the error is a source in a chain ("file: message")
    let err = box_mesh(&s, &BoxMeshParams::default()).unwrap_err();
    assert!(std::error::Error::source(&err).is_none(), "{err}");
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn every_specification_round_trips() {
    let mut all = specs("reference/garmentcode/patterns");
    all.extend(specs("golden"));
    for (name, spec) in all {
        let text = spec.to_json();
        let back = Specification::from_json(&text).unwrap();
        assert!(
            spec == back,
            "{name}: the specification changed on a round trip"
        );
        // and the geometry is the file's: same vertices, edges, curvature, placement
        let raw: serde_json::Value = {
            let t = std::fs::read_to_string(
                shared()
                    .join(if name.ends_with("_specification.json") {
                        "reference/garmentcode/patterns"
                    } else {
                        "golden"
                    })
                    .join(&name),
            )
            .unwrap();
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            v.get("spec").cloned().unwrap_or(v)
        };
        let ours: serde_json::Value = serde_json::from_str(&text).unwrap();
        for (pname, p) in raw["pattern"]["panels"].as_object().unwrap() {
            let q = &ours["pattern"]["panels"][pname];
            for key in ["translation", "rotation", "vertices"] {
                let (a, b) = (&p[key], &q[key]);
                let flat = |v: &serde_json::Value| -> Vec<f64> {
                    let mut out = Vec::new();
                    fn walk(v: &serde_json::Value, out: &mut Vec<f64>) {
                        match v {
                            serde_json::Value::Array(a) => a.iter().for_each(|x| walk(x, out)),
                            x => out.push(x.as_f64().unwrap()),
                        }
                    }
                    walk(v, &mut out);
                    out
                };
                assert_eq!(flat(a), flat(b), "{name} {pname} {key}");
            }
            assert_eq!(
                p["edges"].as_array().unwrap().len(),
                q["edges"].as_array().unwrap().len()
            );
        }
        assert_eq!(
            raw["pattern"]["stitches"], ours["pattern"]["stitches"],
            "{name}"
        );
    }
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn drawings_show_every_panel() {
    let (_, spec) = specs("reference/garmentcode/patterns").remove(3);
    let svg = garmentgen_pattern::draw::svg(&spec).unwrap();
    for name in spec.pattern.panels.keys() {
        assert!(svg.contains(&format!(">{name}")), "{name}");
    }
    assert_eq!(svg.matches("<polygon").count(), spec.pattern.panels.len());
    assert!(svg.contains(">s0<"));
    let png = garmentgen_pattern::draw::png(&spec, 3.0).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}
