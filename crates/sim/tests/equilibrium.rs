//! The scenes with one equilibrium (bench accuracy's): pins hold, the drapes reach the
//! equilibrium that an independent force balance says they should, and stiff materials at
//! large time steps stay finite.

use garmentgen_sim::scenes::{
    cloth_on_sphere, hammock, hanging_sheet, relax_to_rest, static_equilibrium, EquilibriumScene,
};
use garmentgen_sim::{SimParams, Solver};

fn drape(scene: &EquilibriumScene, params: SimParams) -> Vec<[f32; 3]> {
    let mut s = Solver::new(&scene.cloth, &scene.body, None, params);
    for _ in 0..scene.frames {
        s.step_frame();
    }
    assert!(s.all_finite(), "{}: NaN or infinity", scene.name);
    s.x
}

fn params(substeps: u32, iterations: u32) -> SimParams {
    SimParams {
        substeps,
        iterations,
        ..SimParams::default()
    }
}

/// Per free particle: |spring forces + weight| / weight, computed from the rest lengths and
/// masses independently of the solver and of the static solve (springs pull with
/// ke * (length - rest), as XPBD's compliance 1/ke means; the soft material's bending, ke = 1,
/// is left out). Returns the largest over the particles farther than one spacing from a pin,
/// and the median.
fn force_balance(scene: &EquilibriumScene, x: &[[f64; 3]], p: &SimParams) -> (f64, f64) {
    let c = &scene.cloth;
    let n = c.positions.len();
    let mut mass = vec![p.base_mass as f64; n];
    let len = |a: [f32; 3], b: [f32; 3]| {
        ((0..3).map(|k| ((a[k] - b[k]) as f64).powi(2)).sum::<f64>()).sqrt()
    };
    for f in &c.faces {
        let [a, b, d] = f.map(|i| c.positions[i as usize]);
        let (u, v) = (
            [0, 1, 2].map(|k| (b[k] - a[k]) as f64),
            [0, 1, 2].map(|k| (d[k] - a[k]) as f64),
        );
        let cr = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let area = 0.5 * (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt();
        for &i in f {
            mass[i as usize] += p.density as f64 * area / 3.0;
        }
    }
    let mut force: Vec<[f64; 3]> = mass
        .iter()
        .map(|m| [0.0, m * p.gravity as f64, 0.0])
        .collect();
    for &(i, j, rest) in &c.rest_lengths {
        let (a, b) = (x[i as usize], x[j as usize]);
        let l = ((0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>()).sqrt();
        let f = p.spring_ke as f64 * (l - rest as f64) / l;
        for k in 0..3 {
            let d = (b[k] - a[k]) * f;
            force[i as usize][k] += d;
            force[j as usize][k] -= d;
        }
    }
    let near_pin = |i: usize| {
        c.pinned
            .iter()
            .any(|&q| len(c.positions[q as usize], c.positions[i]) < 1.5)
    };
    let mut rel: Vec<f64> = (0..n)
        .filter(|&i| !near_pin(i))
        .map(|i| {
            let f = force[i];
            (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt() / (mass[i] * p.gravity.abs() as f64)
        })
        .collect();
    rel.sort_by(f64::total_cmp);
    (rel[rel.len() - 1], rel[rel.len() / 2])
}

#[test]
fn pinned_edge_holds_and_the_sheet_hangs_in_its_plane() {
    let scene = hanging_sheet(20.0, 1.0);
    let x = drape(&scene, params(10, 1));
    for &i in &scene.cloth.pinned {
        assert_eq!(
            x[i as usize], scene.cloth.positions[i as usize],
            "pin {i} moved"
        );
    }
    // nothing pushes the sheet out of its plane
    let off = x.iter().map(|p| p[2].abs()).fold(0.0, f32::max);
    assert!(off < 1e-3, "sheet left its plane by {off} cm");
    // its weight stretches it: the bottom edge is lower than at rest, by a small strain
    let bottom_rest = scene
        .cloth
        .positions
        .iter()
        .map(|p| p[1])
        .fold(0.0, f32::min);
    let bottom = x.iter().map(|p| p[1]).fold(0.0, f32::min);
    let sag = bottom_rest - bottom;
    assert!(
        sag > 0.0 && sag < 0.05 * 20.0,
        "bottom moved down by {sag} cm"
    );
}

#[test]
fn hammock_settles_at_its_static_equilibrium_and_closer_with_more_substeps() {
    let scene = hammock(16.0, 1.0);
    let n = 17usize;
    let defaults = SimParams::default();
    let cheap = params(10, 1);
    let mut s = Solver::new(&scene.cloth, &scene.body, None, cheap);
    for _ in 0..scene.frames {
        s.step_frame();
    }
    assert!(
        relax_to_rest(&mut s, 1500, 1e-4).is_some(),
        "10 x 1 never came to rest"
    );
    let cheap_rest = s.x.clone();
    // the static solve balances every particle's weight, by this test's own force sum
    let solve = static_equilibrium(&scene.cloth, &defaults, &cheap_rest);
    let exact: Vec<[f32; 3]> = solve
        .positions
        .iter()
        .map(|p| p.map(|c| c as f32))
        .collect();
    let (worst, _) = force_balance(&scene, &solve.positions, &defaults);
    assert!(
        worst < 1e-3,
        "static solve leaves {worst} of a weight unbalanced"
    );
    assert!(
        solve.residual < 1e-6,
        "static solve residual {}",
        solve.residual
    );
    // it sags, symmetric about both axes of the sheet
    let centre_sag = -exact[(n / 2) * n + n / 2][1];
    assert!(centre_sag > 0.5, "hammock sags {centre_sag} cm");
    let mut asymmetry = 0.0f32;
    for r in 0..n {
        for c in 0..n {
            let a = exact[r * n + c][1];
            asymmetry = asymmetry
                .max((a - exact[r * n + (n - 1 - c)][1]).abs())
                .max((a - exact[(n - 1 - r) * n + c][1]).abs());
        }
    }
    assert!(asymmetry < 1e-3 * centre_sag, "asymmetry {asymmetry} cm");
    // the solver's rest state is near it, and nearer with four times the substeps (XPBD's
    // effective stiffness approaches the springs' ke as the time step shrinks)
    let distance = |x: &[[f32; 3]]| -> f32 {
        x.iter()
            .zip(&exact)
            .map(|(a, b)| {
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
            })
            .sum::<f32>()
            / x.len() as f32
    };
    let mut fine = Solver::new(&scene.cloth, &scene.body, None, params(40, 1));
    for _ in 0..scene.frames {
        fine.step_frame();
    }
    assert!(
        relax_to_rest(&mut fine, 1500, 1e-4).is_some(),
        "40 x 1 never came to rest"
    );
    let (d_cheap, d_fine) = (distance(&cheap_rest), distance(&fine.x));
    assert!(
        d_cheap < 0.1 * centre_sag,
        "10 x 1 rests {d_cheap} cm from the equilibrium"
    );
    assert!(
        d_fine < 0.5 * d_cheap,
        "40 x 1 rests {d_fine} cm from the equilibrium, 10 x 1 {d_cheap} cm"
    );
}

#[test]
fn cloth_comes_to_rest_on_the_sphere_without_entering_it() {
    let radius = 40.0;
    let scene = cloth_on_sphere(20.0, 1.0, radius);
    let p = params(10, 1);
    let x = drape(&scene, p.clone());
    let centre = [0.0f32, -radius, 0.0];
    let dist: Vec<f32> = x
        .iter()
        .map(|q| {
            ((q[0] - centre[0]).powi(2) + (q[1] - centre[1]).powi(2) + (q[2] - centre[2]).powi(2))
                .sqrt()
        })
        .collect();
    let lowest = dist.iter().copied().fold(f32::INFINITY, f32::min);
    let highest = dist.iter().copied().fold(0.0, f32::max);
    // the icosphere's flat faces lie up to radius * (1 - cos(half an edge's angle)) inside
    assert!(
        lowest > radius - 0.05,
        "a particle is {} cm inside the sphere",
        radius - lowest
    );
    // it rests on the cap: every particle within the contact band (no folds standing off)
    assert!(
        highest < radius + p.body_thickness + 2.0 * p.particle_radius + 0.3,
        "a particle stands {} cm off the sphere",
        highest - radius
    );
}

#[test]
fn stiff_material_at_one_substep_per_frame_stays_finite() {
    for scene in [hammock(16.0, 1.0), cloth_on_sphere(20.0, 1.0, 40.0)] {
        let d = SimParams::default();
        let p = SimParams {
            spring_ke: d.spring_ke * 100.0,
            bend_ke: d.bend_ke * 100.0,
            ..params(1, 1)
        };
        let x = drape(&scene, p);
        let spread = x
            .iter()
            .map(|q| q.iter().map(|c| c.abs()).fold(0.0, f32::max))
            .fold(0.0, f32::max);
        assert!(
            spread < 100.0,
            "{}: a particle went {spread} cm away",
            scene.name
        );
    }
}

#[test]
fn linear_damping_ends_the_swing_and_keeps_the_static_state() {
    let scene = hammock(16.0, 1.0);
    let run = |linear_damping: f32| {
        let p = SimParams {
            linear_damping,
            ..params(10, 1)
        };
        let mut s = Solver::new(&scene.cloth, &scene.body, None, p);
        let mut before = s.x.clone();
        for _ in 0..scene.frames {
            before.copy_from_slice(&s.x);
            s.step_frame();
        }
        assert!(s.all_finite());
        let speed =
            s.x.iter()
                .zip(&before)
                .map(|(a, b)| {
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
                        * 60.0
                })
                .fold(0.0f32, f32::max);
        (s.x, speed)
    };
    let (swinging, speed) = run(0.0);
    let (damped, damped_speed) = run(1.0);
    let exact = static_equilibrium(&scene.cloth, &SimParams::default(), &swinging);
    let distance = |x: &[[f32; 3]]| -> f64 {
        x.iter()
            .zip(&exact.positions)
            .map(|(a, b)| {
                (0..3)
                    .map(|k| (a[k] as f64 - b[k]).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max)
    };
    assert!(
        damped_speed < 0.25 * speed,
        "after {} frames: {damped_speed} cm/s with linear damping, {speed} cm/s without",
        scene.frames
    );
    assert!(
        distance(&damped) < distance(&swinging),
        "damped drape {} cm from the equilibrium at most, undamped {} cm",
        distance(&damped),
        distance(&swinging)
    );
}
