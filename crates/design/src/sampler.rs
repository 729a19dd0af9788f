//! GarmentCodeData's sampler (`DesignSampler.randomize`): every parameter, in file order and
//! independently, keeps its default with probability `default_prob`; otherwise it is drawn
//! uniformly over its range with the default excluded (discrete options without it; numbers
//! redrawn while they equal it, floats within 1e-4). A parameter without `default_prob` is
//! uniform over its whole range. Seeded by the caller's generator: same generator state, same
//! design.

use rand::Rng;

use crate::design::Design;
use crate::space::{DesignSpace, Kind, Leaf};
use crate::value::Value;

/// Draws redone at most this often before the default is let through (a range holding only the
/// default).
const MAX_REDRAWS: usize = 1000;

/// One design drawn from `space` as GarmentCode's sampler draws it: a parameter with a
/// `default_prob` keeps its default with that probability and is otherwise drawn uniformly from
/// its range without the default; one without is drawn uniformly from its whole range.
pub fn sample(space: &DesignSpace, rng: &mut impl Rng) -> Design {
    Design::new(
        space
            .leaves
            .iter()
            .map(|leaf| (leaf.path.clone(), draw(leaf, rng)))
            .collect(),
    )
}

fn draw(leaf: &Leaf, rng: &mut impl Rng) -> Value {
    if let Some(p) = leaf.default_prob {
        if rng.random::<f64>() < p {
            return leaf.default.clone();
        }
    }
    let avoid_default = leaf.default_prob.is_some();
    match leaf.kind {
        Kind::Bool | Kind::Select | Kind::SelectNull => {
            let mut options = leaf.range.clone();
            if leaf.kind == Kind::SelectNull && !options.iter().any(Value::is_null) {
                options.push(Value::Null);
            }
            if avoid_default {
                options.retain(|o| !o.same(&leaf.default));
            }
            if options.is_empty() {
                return leaf.default.clone();
            }
            options[rng.random_range(0..options.len())].clone()
        }
        Kind::Int => {
            let (lo, hi) = leaf.bounds().expect("checked on load");
            let (lo, hi) = (lo.ceil() as i64, hi.floor() as i64);
            let d = leaf.default.as_f64().expect("checked on load");
            for _ in 0..MAX_REDRAWS {
                let x = rng.random_range(lo..=hi);
                if !avoid_default || x as f64 != d {
                    return Value::Int(x);
                }
            }
            leaf.default.clone()
        }
        Kind::Float => {
            let (lo, hi) = leaf.bounds().expect("checked on load");
            let d = leaf.default.as_f64().expect("checked on load");
            for _ in 0..MAX_REDRAWS {
                let x = lo + (hi - lo) * rng.random::<f64>();
                if !avoid_default || (x - d).abs() >= 1e-4 {
                    return Value::Float(x);
                }
            }
            leaf.default.clone()
        }
    }
}
