//! Property tests of the parsers a user feeds: pipeline.toml, specification JSON, design YAML,
//! body YAML and OBJ. Each case takes a real document of the corpus (tests/fuzz_corpus, made by
//! the pipeline itself, and the embedded pipeline.toml and design space), damages it with a
//! few structure-aware mutations (numbers replaced by extremes, bytes cut, garbage inserted,
//! lines repeated or swapped, the text cut off) and feeds it on as far as a user's input goes:
//! a specification that parses is box-meshed, an OBJ that parses is checked as a body, a
//! configuration that parses builds its stages. Every input must give an error or a result,
//! never a panic (an abort ends the test binary, which fails too).
//!
//! Cases per parser: 256 by default (what CI runs), `PROPTEST_CASES` to change it.

use proptest::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

const SPECS: [&str; 2] = [
    include_str!("fuzz_corpus/skirt_specification.json"),
    include_str!("fuzz_corpus/design_specification.json"),
];
const DESIGN_YAMLS: [&str; 2] = [
    include_str!("../data/design_space/default.yaml"),
    include_str!("fuzz_corpus/design_params.yaml"),
];
const BODY_YAML: &str = include_str!("fuzz_corpus/body_measurements.yaml");
const OBJ: &str = include_str!("fuzz_corpus/box_mesh.obj");

/// Values that break careless numeric code.
const EXTREMES: [&str; 14] = [
    "1e308",
    "-1e308",
    "1e30",
    "-1e30",
    "0",
    "-0",
    "nan",
    "inf",
    "-inf",
    "1e-320",
    "99999999999999999999",
    "-1",
    "4294967296",
    "1e400",
];

const GARBAGE: [&str; 10] = [
    "{",
    "}",
    "[",
    "]",
    "\"",
    ":",
    ",",
    "\n",
    "#",
    "\u{0}\u{ff}\u{1F600}",
];

/// One mutation: a kind, and two numbers that place and size it.
type Mutation = (u8, u32, u32);

/// Applies the mutations to `text`, in order.
fn mutate(text: &str, mutations: &[Mutation]) -> String {
    let mut s = text.to_string();
    for &(kind, a, b) in mutations {
        let n = s.len().max(1);
        let at = floor_char(&s, a as usize % n);
        match kind % 6 {
            // a number replaced by an extreme value
            0 => {
                let starts: Vec<usize> = s
                    .char_indices()
                    .filter(|(i, c)| {
                        (c.is_ascii_digit() || *c == '-')
                            && !s[..*i].ends_with(|p: char| p.is_ascii_alphanumeric() || p == '.')
                    })
                    .map(|(i, _)| i)
                    .collect();
                if starts.is_empty() {
                    continue;
                }
                let start = starts[a as usize % starts.len()];
                let len = s[start..]
                    .find(|c: char| {
                        !(c.is_ascii_digit() || matches!(c, '-' | '.' | 'e' | 'E' | '+'))
                    })
                    .unwrap_or(s.len() - start);
                let value = EXTREMES[b as usize % EXTREMES.len()];
                s.replace_range(start..start + len, value);
            }
            // bytes cut out
            1 => {
                let end = floor_char(&s, (at + (b as usize % 64) + 1).min(s.len()));
                s.replace_range(at..end, "");
            }
            // garbage inserted
            2 => s.insert_str(at, GARBAGE[b as usize % GARBAGE.len()]),
            // a line repeated
            3 => {
                let lines: Vec<&str> = s.lines().collect();
                if lines.is_empty() {
                    continue;
                }
                let k = a as usize % lines.len();
                let mut out: Vec<&str> = lines.clone();
                out.insert(k, lines[k]);
                s = out.join("\n");
            }
            // two lines swapped
            4 => {
                let mut lines: Vec<&str> = s.lines().collect();
                if lines.len() < 2 {
                    continue;
                }
                let (i, j) = (a as usize % lines.len(), b as usize % lines.len());
                lines.swap(i, j);
                s = lines.join("\n");
            }
            // the text cut off
            _ => s.truncate(at),
        }
    }
    s
}

fn floor_char(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec((any::<u8>(), any::<u32>(), any::<u32>()), 1..6)
}

/// Runs `f`; a panic fails the case with the input that caused it.
fn no_panic(what: &str, input: &str, f: impl FnOnce()) -> Result<(), TestCaseError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(()) => Ok(()),
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            let head: String = input.chars().take(2000).collect();
            Err(TestCaseError::fail(format!(
                "{what} panicked: {msg}\ninput:\n{head}"
            )))
        }
    }
}

proptest! {
    #[test]
    fn pipeline_toml_gives_an_error_or_stages(m in mutations()) {
        let text = mutate(garmentgen::config::DEFAULT_PIPELINE_TOML, &m);
        let dir = tempfile::tempdir().unwrap();
        no_panic("pipeline.toml", &text, || {
            let Ok(config) = garmentgen::config::parse_config(&text, "fuzz.toml") else {
                return;
            };
            let loaded = garmentgen::config::LoadedConfig {
                config,
                source: "fuzz.toml".into(),
                base_dir: dir.path().to_path_buf(),
                text: text.clone(),
            };
            if let Err(e) = loaded.config.validate() {
                let _ = loaded.locate(e).to_string();
                return;
            }
            if let Err(e) = garmentgen::registry::build_pipeline(&loaded, Some(dir.path().join("ds"))) {
                let _ = e.to_string();
            }
        })?;
    }

    #[test]
    fn a_specification_gives_an_error_or_a_box_mesh(doc in 0..SPECS.len(), m in mutations()) {
        let text = mutate(SPECS[doc], &m);
        no_panic("specification", &text, || {
            let Ok(spec) = garmentgen_pattern::Specification::from_json(&text) else {
                return;
            };
            let params = garmentgen_boxmesh::BoxMeshParams {
                resolution_cm: 4.0,
                ..garmentgen_boxmesh::BoxMeshParams::default()
            };
            let _ = garmentgen_boxmesh::box_mesh(&spec, &params).map(|b| b.positions.len());
            let _ = garmentgen_pattern::draw::png(&spec, 3.0).map(|b| b.len());
        })?;
    }

    #[test]
    fn a_design_yaml_gives_an_error_or_a_space(doc in 0..DESIGN_YAMLS.len(), m in mutations()) {
        let text = mutate(DESIGN_YAMLS[doc], &m);
        no_panic("design YAML", &text, || {
            let _ = garmentgen_design::DesignSpace::from_yaml(&text, "fuzz.yaml")
                .map(|s| s.leaves.len());
        })?;
    }

    #[test]
    fn a_body_yaml_gives_an_error_or_measurements(m in mutations()) {
        let text = mutate(BODY_YAML, &m);
        no_panic("body YAML", &text, || {
            let _ = garmentgen_design::BodyParams::from_yaml(&text, "fuzz.yaml");
        })?;
    }

    #[test]
    fn an_obj_gives_an_error_or_a_checked_mesh(m in mutations()) {
        let text = mutate(OBJ, &m);
        no_panic("OBJ", &text, || {
            let path = Path::new("fuzz.obj");
            if let Ok(mesh) = garmentgen_mesh::obj::parse_obj(&text, path) {
                let _ = mesh.topology();
                let _ = garmentgen_body::import::check_body_units("fuzz.obj", &mesh);
            }
            let _ = garmentgen_mesh::obj::parse_obj_uvs(&text, path);
        })?;
    }
}

/// The OBJ corpus as the binary PLY the meshes stage writes (per-corner UVs), and where its
/// header ends.
fn ply_corpus() -> (Vec<u8>, usize) {
    let path = Path::new("corpus.obj");
    let mesh = garmentgen_mesh::obj::parse_obj(OBJ, path).unwrap();
    let uvs = garmentgen_mesh::obj::parse_obj_uvs(OBJ, path).unwrap();
    let positions: Vec<[f32; 3]> = mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect();
    let corners = garmentgen_mesh::ply_mesh::corner_uvs(&uvs.uvs, &uvs.face_uvs);
    let bytes = garmentgen_mesh::ply_mesh::write_ply_mesh(
        &positions,
        &mesh.faces,
        Some(&corners),
        &["fuzz corpus"],
    )
    .unwrap();
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    (bytes, end)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A damaged PLY (its header edited as text, bytes of its body overwritten, cut short) is
    /// an error or a mesh whose faces point at its vertices, never a panic.
    #[test]
    fn a_ply_mesh_gives_an_error_or_a_checked_mesh(
        m in mutations(),
        writes in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..8),
        cut in proptest::option::of(any::<usize>()),
    ) {
        let (ply, end) = ply_corpus();
        let mut bytes = mutate(std::str::from_utf8(&ply[..end]).unwrap(), &m).into_bytes();
        bytes.extend_from_slice(&ply[end..]);
        for (at, b) in writes {
            let n = bytes.len();
            bytes[at % n] = b;
        }
        if let Some(c) = cut {
            bytes.truncate(c % (bytes.len() + 1));
        }
        let shown = String::from_utf8_lossy(&bytes[..bytes.len().min(1500)]).into_owned();
        let mut checked = Ok(());
        no_panic("PLY mesh", &shown, || {
            if let Ok(mesh) = garmentgen_mesh::ply_mesh::read_ply_mesh(&bytes) {
                let n = mesh.positions.len();
                if mesh.faces.iter().flatten().any(|&v| v as usize >= n) {
                    checked = Err(TestCaseError::fail("a face points past the vertices"));
                }
                if mesh.corner_uvs.as_ref().is_some_and(|u| u.len() != mesh.faces.len()) {
                    checked = Err(TestCaseError::fail("UVs for other faces"));
                }
            }
        })?;
        checked?;
    }
}

#[test]
fn the_ply_corpus_reads_back_as_the_obj() {
    let (ply, _) = ply_corpus();
    let mesh = garmentgen_mesh::ply_mesh::read_ply_mesh(&ply).unwrap();
    let obj = garmentgen_mesh::obj::parse_obj(OBJ, Path::new("corpus.obj")).unwrap();
    assert_eq!(mesh.faces, obj.faces);
    assert_eq!(mesh.positions.len(), obj.positions.len());
}

#[test]
fn the_mutations_damage_what_they_are_given() {
    // each kind changes the text (so the cases are not the corpus unchanged)
    let text = "a = 12.5\nb = [1, 2]\nc = \"x\"\n";
    for kind in 0..6u8 {
        let out = mutate(text, &[(kind, 3, 1)]);
        assert_ne!(out, text, "mutation kind {kind}");
    }
    assert!(mutate(text, &[(0, 0, 0)]).contains("1e308"));
}
