//! The design space: GarmentCode's files load unchanged, ours is the same space, the sampler
//! follows GarmentCodeData's rule, the combination rules reject what GarmentCodeData rejects.

use garmentgen_design::{
    check_combination, sample, BodyParams, Design, DesignSpace, Kind, Rejection, Value,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared")
}

fn read_space(path: &Path) -> DesignSpace {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    DesignSpace::from_yaml(&text, &path.display().to_string()).unwrap_or_else(|e| panic!("{e}"))
}

fn garmentcode_space(name: &str) -> DesignSpace {
    read_space(
        &shared()
            .join("reference/garmentcode/design_params")
            .join(name),
    )
}

fn ours() -> DesignSpace {
    read_space(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/design_space/default.yaml"))
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn garmentcode_files_load_and_ours_is_the_same_space() {
    let default = garmentcode_space("default.yaml");
    let tshirt = garmentcode_space("t-shirt.yaml");
    assert_eq!(default.leaves.len(), 122);
    assert_eq!(tshirt.leaves.len(), 122);
    // t-shirt.yaml: an upper Shirt with sleeves, the rest the same
    let differ: Vec<&str> = default
        .leaves
        .iter()
        .zip(&tshirt.leaves)
        .filter(|(a, b)| a != b)
        .map(|(a, _)| a.path.as_str())
        .collect();
    assert_eq!(differ, ["meta.upper", "sleeve.sleeveless"]);
    assert_eq!(
        tshirt.leaf("meta.upper").unwrap().default,
        Value::Str("Shirt".into())
    );
    // data/design_space/default.yaml: the same leaves, in the same order
    assert_eq!(ours().leaves, default.leaves);
    // a few leaves as the notes list them
    let l = default
        .leaf("flare-skirt.skirt-many-panels.panel_curve")
        .unwrap();
    assert_eq!(l.kind, Kind::Select);
    assert_eq!(l.range.len(), 8);
    let w = default.leaf("waistband.width").unwrap();
    assert_eq!(
        (w.kind, w.bounds(), w.default_prob),
        (Kind::Float, Some((0.1, 1.0)), Some(0.5))
    );
    assert_eq!(default.leaf("sleeve.length").unwrap().default_prob, None);
    // our YAML reads back as the same space, with a design's values at full precision
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let d = sample(&default, &mut rng);
    let back = DesignSpace::from_yaml(&default.to_yaml(Some(&d)), "written").unwrap();
    assert_eq!(back.defaults(), d);
    let spaces_equal = back.leaves.iter().zip(&default.leaves).all(|(a, b)| {
        (&a.path, &a.range, a.kind, a.default_prob) == (&b.path, &b.range, b.kind, b.default_prob)
    });
    assert!(spaces_equal);
}

#[test]
fn bad_files_are_named_with_the_parameter() {
    let cases = [
        ("design:\n  a:\n    b:\n      v: 1\n      range: [0, 2]\n", "a.b: missing `type`"),
        ("design:\n  a:\n    v: 1\n    range: [0, 2]\n    type: real\n", "a.type: unknown type"),
        ("design:\n  a:\n    v: 1.0\n    range: [2.0, 0.0]\n    type: float\n", "a.range: lower end"),
        ("design:\n  a:\n    v: 1.0\n    range: [0.0]\n    type: float\n", "a.range: expected [lo, hi]"),
        ("design:\n  a:\n    v: X\n    range: [Y, Z]\n    type: select\n    default_prob: 0.5\n", "a: default X is not among"),
        ("design:\n  a:\n    v: 1.0\n    range: [0.0, 2.0]\n    type: float\n    default_prob: 1.5\n", "a.default_prob: 1.5 is not a probability"),
        ("design: [1, 2]\n", "expected a mapping"),
    ];
    for (text, want) in cases {
        let e = DesignSpace::from_yaml(text, "space.yaml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("space.yaml: ") && e.contains(want), "{e}");
    }
}

/// Every golden design of ../shared/golden (made by GarmentCode) has a value for exactly the
/// parameters of the space, each within its range.
#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn golden_designs_fit_the_space() {
    let space = garmentcode_space("default.yaml");
    let mut n = 0;
    for entry in std::fs::read_dir(shared().join("golden")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let g: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let values = g["design_values"].as_object().unwrap();
        let keys: Vec<&str> = values.keys().map(|k| k.as_str()).collect();
        let paths: Vec<&str> = space.leaves.iter().map(|l| l.path.as_str()).collect();
        let (mut a, mut b) = (keys.clone(), paths.clone());
        a.sort();
        b.sort();
        assert_eq!(a, b, "{}", path.display());
        for leaf in &space.leaves {
            let v = &values[&leaf.path];
            let ok = match leaf.kind {
                Kind::Float | Kind::Int => {
                    let (lo, hi) = leaf.bounds().unwrap();
                    v.as_f64().is_some_and(|x| x >= lo - 1e-9 && x <= hi + 1e-9)
                }
                Kind::Bool => v.is_boolean(),
                Kind::Select | Kind::SelectNull => {
                    (v.is_null() && leaf.kind == Kind::SelectNull)
                        || leaf.range.iter().any(|r| match r {
                            Value::Str(s) => v.as_str() == Some(s),
                            Value::Null => v.is_null(),
                            r => r.as_f64().is_some() && r.as_f64() == v.as_f64(),
                        })
                }
            };
            assert!(ok, "{}: {} = {v}", path.display(), leaf.path);
        }
        n += 1;
    }
    assert_eq!(n, 48);
}

fn draws(n: usize, seed: u64) -> Vec<Design> {
    let space = garmentcode_space("default.yaml");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| sample(&space, &mut rng)).collect()
}

fn share(designs: &[Design], path: &str, value: &Value) -> f64 {
    designs
        .iter()
        .filter(|d| d.get(path).unwrap().same(value))
        .count() as f64
        / designs.len() as f64
}

/// 20,000 draws: the top-level marginals of the notes (§4.2), defaults with their
/// probability, non-default draws uniform over the range without the default.
#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn sampling_follows_garmentcodedatas_rule() {
    let d = draws(20_000, 11);
    let s = |v: &str| Value::Str(v.into());
    let close = |got: f64, want: f64, what: &str| {
        assert!((got - want).abs() < 0.012, "{what}: {got} vs {want}")
    };
    close(share(&d, "meta.upper", &Value::Null), 0.3, "upper none");
    close(
        share(&d, "meta.upper", &s("FittedShirt")),
        0.35,
        "FittedShirt",
    );
    close(share(&d, "meta.upper", &s("Shirt")), 0.35, "Shirt");
    close(share(&d, "meta.wb", &Value::Null), 0.5, "wb none");
    close(share(&d, "meta.wb", &s("StraightWB")), 0.25, "StraightWB");
    close(share(&d, "meta.bottom", &Value::Null), 0.3, "bottom none");
    for b in [
        "SkirtCircle",
        "AsymmSkirtCircle",
        "GodetSkirt",
        "Pants",
        "Skirt2",
        "SkirtManyPanels",
        "PencilSkirt",
        "SkirtLevels",
    ] {
        close(share(&d, "meta.bottom", &s(b)), 0.0875, b);
    }
    // float with default_prob 0.5: half at the default, the rest uniform on [0.1, 1] away from it
    close(
        share(&d, "waistband.width", &Value::Float(0.2)),
        0.5,
        "width default",
    );
    let other: Vec<f64> = d
        .iter()
        .map(|x| x.num("waistband.width").unwrap())
        .filter(|&x| x != 0.2)
        .collect();
    assert!(other
        .iter()
        .all(|&x| (0.1..=1.0).contains(&x) && (x - 0.2).abs() >= 1e-4));
    let below = other.iter().filter(|&&x| x < 0.55).count() as f64 / other.len() as f64;
    close(below, 0.5, "uniform halves");
    // int without default_prob: uniform over 2..=8, ends included
    for k in 2..=8 {
        close(
            share(&d, "collar.component.depth", &Value::Int(k)),
            1.0 / 7.0,
            "depth",
        );
    }
    // bool with default_prob 0.8
    close(
        share(&d, "shirt.strapless", &Value::Bool(false)),
        0.8,
        "strapless",
    );
    // select without default_prob: uniform over the options, the default included
    close(
        share(&d, "godet-skirt.num_inserts", &Value::Int(4)),
        0.2,
        "inserts",
    );
    // never reachable: default_prob 1
    assert!(d
        .iter()
        .all(|x| x.get("pencil-skirt.style_side_cut").unwrap().is_null()));
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn same_seed_same_designs() {
    assert_eq!(draws(50, 3), draws(50, 3));
    assert_ne!(draws(50, 3), draws(50, 4));
}

/// The rejection rules on 20,000 draws, against their probabilities under the sampler
/// (independent parameters): empty or belt-only = P(no upper) P(no bottom) = 0.09.
#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn combination_rules_reject_what_garmentcodedata_rejects() {
    let d = draws(20_000, 12);
    let mut count: HashMap<Option<Rejection>, usize> = HashMap::new();
    for x in &d {
        *count
            .entry(check_combination(x).unwrap().err())
            .or_default() += 1;
    }
    let rate = |r: Option<Rejection>| *count.get(&r).unwrap_or(&0) as f64 / d.len() as f64;
    assert!(
        (rate(Some(Rejection::EmptyOrBeltOnly)) - 0.09).abs() < 0.01,
        "{count:?}"
    );
    // Skirt2 ruffles: no upper 0.3 x a Skirt2 base (Skirt2 0.0875 + godet on Skirt2
    // 0.0875 x 0.3 + levels on Skirt2 0.0875 / 4 = 0.1356) x ruffle > 1 (the default 1.3 and
    // every other draw from [1, 2]) x a loose belt (none 0.5, or waist > 1: 0.5 x 0.3) = 0.0264
    let s2 = rate(Some(Rejection::Skirt2RufflesWithoutSnugBelt));
    assert!((s2 - 0.0264).abs() < 0.004, "{s2}");
    // flared: no upper 0.3 x (loose 0.65 + snug 0.35 x width <= 0.25 (0.5 + 0.5 x 0.15 / 0.9))
    // x (circle, asymmetric, many panels 0.2625 x P(length > 0.5 or suns > 0.75) 0.786 +
    // levels on a circle 0.04375 x 0.859) = 0.0625
    let flare = rate(Some(Rejection::FlareSkirtWithoutSnugBelt));
    assert!((flare - 0.0625).abs() < 0.006, "{flare}");
    // cases
    let space = garmentcode_space("default.yaml");
    let mut x = space.defaults();
    assert_eq!(
        check_combination(&x).unwrap(),
        Err(Rejection::EmptyOrBeltOnly)
    );
    x.set("meta.wb", Value::Str("StraightWB".into()));
    assert_eq!(
        check_combination(&x).unwrap(),
        Err(Rejection::EmptyOrBeltOnly)
    );
    x.set("meta.bottom", Value::Str("SkirtCircle".into()));
    x.set("flare-skirt.length", Value::Float(0.6));
    assert_eq!(
        check_combination(&x).unwrap(),
        Err(Rejection::FlareSkirtWithoutSnugBelt)
    );
    x.set("waistband.width", Value::Float(0.3));
    assert_eq!(check_combination(&x).unwrap(), Ok(()));
    x.set("meta.bottom", Value::Str("Pants".into()));
    x.set("meta.wb", Value::Null);
    assert_eq!(check_combination(&x).unwrap(), Ok(()));
    x.set("meta.bottom", Value::Null);
    x.set("meta.upper", Value::Str("Shirt".into()));
    assert_eq!(check_combination(&x).unwrap(), Ok(()));
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn body_parameters_of_mean_all() {
    let path = shared().join("reference/garmentcode/bodies/mean_all.yaml");
    let b =
        BodyParams::from_yaml(&std::fs::read_to_string(&path).unwrap(), "mean_all.yaml").unwrap();
    // the derived quantities of the notes (§5.2)
    let near = |k: &str, want: f64| assert!((b.get(k).unwrap() - want).abs() < 1e-4, "{k}");
    near("_waist_level", 108.7725);
    near("_leg_length", 85.2888);
    near("_base_sleeve_balance", 34.4568);
    near("_bust_line", 22.657433);
    near("_hip_inclination", 4.932445);
    near("_armscye_depth", 15.3679);
    let e = BodyParams::from_yaml("body:\n  height: 170\n", "b.yaml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("b.yaml") && e.contains("head_l"), "{e}");
}
