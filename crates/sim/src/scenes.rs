//! Scenes with one equilibrium, where the solver's error can be measured against a converged
//! reference (a garment's folds depend on its path, so a finer drape of a garment ends in
//! different, equally valid folds): a sheet hanging from one edge, a sheet pinned along two
//! opposite edges sagging under its own weight (a hammock), and a small square cloth resting on
//! a sphere. Units: centimetres; y up.

use crate::bvh::BodyBvh;
use crate::solver::{ClothScene, Solver};
use crate::vec::*;

/// A cloth, what it collides with, and how long to drape it.
pub struct EquilibriumScene {
    /// Its name in the bench's table.
    pub name: &'static str,
    /// One line: what the scene is and where its equilibrium is.
    pub description: String,
    /// The cloth.
    pub cloth: ClothScene,
    /// What it collides with.
    pub body: BodyBvh,
    /// Frames to drape, as the pipeline would (then the bench relaxes each drape to rest).
    pub frames: u32,
    /// Where [`static_equilibrium`] starts: from the rest state (true) or from a drape.
    pub solve_from_rest: bool,
}

/// A regular grid of `columns` x `rows` squares of side `spacing_cm`, each cut into two
/// triangles along alternating diagonals (so the mesh has the square's mirror symmetries),
/// in the plane spanned by `u` and `v` from `origin`. Returns positions and faces (the normal
/// is u x v).
pub fn grid(
    columns: u32,
    rows: u32,
    spacing_cm: f32,
    origin: V3,
    u: V3,
    v: V3,
) -> (Vec<V3>, Vec<[u32; 3]>) {
    let mut positions = Vec::with_capacity(((columns + 1) * (rows + 1)) as usize);
    for r in 0..=rows {
        for c in 0..=columns {
            positions.push(add(
                origin,
                add(
                    scale(u, c as f32 * spacing_cm),
                    scale(v, r as f32 * spacing_cm),
                ),
            ));
        }
    }
    let at = |c: u32, r: u32| r * (columns + 1) + c;
    let mut faces = Vec::with_capacity((2 * columns * rows) as usize);
    for r in 0..rows {
        for c in 0..columns {
            let (a, b, cc, d) = (at(c, r), at(c + 1, r), at(c + 1, r + 1), at(c, r + 1));
            if (c + r) % 2 == 0 {
                faces.push([a, b, cc]);
                faces.push([a, cc, d]);
            } else {
                faces.push([a, b, d]);
                faces.push([b, cc, d]);
            }
        }
    }
    (positions, faces)
}

/// A sphere of `radius_cm` around `centre`: an icosahedron subdivided `subdivisions` times
/// (20 * 4^s faces), wound with outward normals.
pub fn icosphere(radius_cm: f32, centre: V3, subdivisions: u32) -> (Vec<V3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut unit: Vec<V3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&p| normalize(p))
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoints = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, unit: &mut Vec<V3>| -> u32 {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                unit.push(normalize(scale(
                    add(unit[a as usize], unit[b as usize]),
                    0.5,
                )));
                unit.len() as u32 - 1
            })
        };
        let mut finer = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = midpoint(a, b, &mut unit);
            let bc = midpoint(b, c, &mut unit);
            let ca = midpoint(c, a, &mut unit);
            finer.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = finer;
    }
    for f in &mut faces {
        let [a, b, c] = f.map(|i| unit[i as usize]);
        if dot(cross(sub(b, a), sub(c, a)), add(add(a, b), c)) < 0.0 {
            f.swap(1, 2);
        }
    }
    let positions = unit
        .iter()
        .map(|&p| add(centre, scale(p, radius_cm)))
        .collect();
    (positions, faces)
}

/// A body far from the cloth (the solver always has one): a small sphere 10 m below.
fn far_body() -> BodyBvh {
    let (p, f) = icosphere(1.0, [0.0, -1000.0, 0.0], 0);
    BodyBvh::new(p, f, |_| true)
}

/// A `side_cm` square sheet hanging in the xy plane from its top edge, which is pinned
/// (`spacing_cm` grid). It starts flat and unstretched; its equilibrium is the same plane,
/// stretched by its own weight (most at the top).
pub fn hanging_sheet(side_cm: f32, spacing_cm: f32) -> EquilibriumScene {
    let n = (side_cm / spacing_cm).round().max(1.0) as u32;
    let (positions, faces) = grid(
        n,
        n,
        spacing_cm,
        [-side_cm / 2.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
    );
    let pinned = (0..=n).collect();
    EquilibriumScene {
        name: "hanging",
        description: format!(
            "a {side_cm} cm square sheet ({} vertices) pinned along its top edge, hanging in its own plane",
            positions.len()
        ),
        cloth: ClothScene {
            pinned,
            ..ClothScene::from_mesh(positions, faces)
        },
        body: far_body(),
        frames: 240,
        // by symmetry the equilibrium lies in the sheet's plane, where the rest state starts
        // (out of it, with no bending in the static solve, the slight compression across the
        // lower sheet would buckle)
        solve_from_rest: true,
    }
}

/// A horizontal `side_cm` square grid centred on the y axis at height `y_cm`: its cells per
/// side, vertices (row-major, rows along z) and triangles.
fn horizontal_square(side_cm: f32, spacing_cm: f32, y_cm: f32) -> (u32, Vec<V3>, Vec<[u32; 3]>) {
    let n = (side_cm / spacing_cm).round().max(1.0) as u32;
    let (positions, faces) = grid(
        n,
        n,
        spacing_cm,
        [-side_cm / 2.0, y_cm, -side_cm / 2.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0],
    );
    (n, positions, faces)
}

/// A `side_cm` square sheet, horizontal, pinned along two opposite edges: it sags under its own
/// weight into one stretched surface, symmetric about both of its axes (the sag depends on the
/// stretch stiffness, which XPBD reaches only with enough substeps and iterations).
pub fn hammock(side_cm: f32, spacing_cm: f32) -> EquilibriumScene {
    let (n, positions, faces) = horizontal_square(side_cm, spacing_cm, 0.0);
    let pinned = (0..=n)
        .flat_map(|r| [r * (n + 1), r * (n + 1) + n])
        .collect();
    EquilibriumScene {
        name: "hammock",
        description: format!(
            "a {side_cm} cm square sheet ({} vertices) pinned along two opposite edges, sagging under its weight",
            positions.len()
        ),
        cloth: ClothScene {
            pinned,
            ..ClothScene::from_mesh(positions, faces)
        },
        body: far_body(),
        frames: 360,
        // flat, the springs carry no vertical load: the solve starts from a sagged drape
        solve_from_rest: false,
    }
}

/// A `side_cm` square sheet dropped flat, from just above, onto the top of a sphere of
/// `radius_cm` (large enough that the sheet covers a shallow cap and stays without folds):
/// it comes to rest on the cap, held by contact and friction.
pub fn cloth_on_sphere(side_cm: f32, spacing_cm: f32, radius_cm: f32) -> EquilibriumScene {
    let (_, positions, faces) = horizontal_square(side_cm, spacing_cm, 0.5);
    let (body_p, body_f) = icosphere(radius_cm, [0.0, -radius_cm, 0.0], 5);
    EquilibriumScene {
        name: "sphere",
        description: format!(
            "a {side_cm} cm square sheet ({} vertices) dropped onto a sphere of radius {radius_cm} cm ({} faces)",
            positions.len(),
            body_f.len()
        ),
        cloth: ClothScene::from_mesh(positions, faces),
        body: BodyBvh::new(body_p, body_f, |_| true),
        frames: 300,
        // contacts and friction: no static solve (the rest state depends on the path)
        solve_from_rest: false,
    }
}

/// The scenes whose equilibrium `static_equilibrium` solves (pinned, no contacts), at the sizes
/// `garmentgen bench accuracy` uses (1 cm spacing, as the pipeline's box meshes).
pub fn equilibrium_scenes() -> Vec<EquilibriumScene> {
    vec![hanging_sheet(30.0, 1.0), hammock(20.0, 1.0)]
}

/// Kinetic damping (dynamic relaxation): frames on from the solver's state, every particle
/// stopped whenever the motion's energy has just peaked, until no particle moves
/// `tolerance_cm` in 30 frames. Takes a drape to the static state of its own settings (the
/// XPBD fixed point, which depends on the substeps and iterations) without the slow swing of a
/// lightly damped cloth. Returns the frames it took (None: not within `max_frames`).
pub fn relax_to_rest(solver: &mut Solver<'_>, max_frames: u32, tolerance_cm: f32) -> Option<u32> {
    let largest_move = |a: &[V3], b: &[V3]| {
        a.iter()
            .zip(b)
            .map(|(p, q)| norm(sub(*p, *q)))
            .fold(0.0f32, f32::max)
    };
    let mut window_start = solver.x.clone();
    let mut before = solver.x.clone();
    let mut previous_energy = 0.0f64;
    for frame in 1..=max_frames {
        before.copy_from_slice(&solver.x);
        solver.step_frame();
        let energy: f64 = solver
            .x
            .iter()
            .zip(&before)
            .map(|(a, b)| {
                let d = sub(*a, *b);
                dot(d, d) as f64
            })
            .sum();
        if energy < previous_energy {
            solver.halt();
            previous_energy = 0.0;
        } else {
            previous_energy = energy;
        }
        if frame % 30 == 0 {
            if largest_move(&solver.x, &window_start) < tolerance_cm {
                return Some(frame);
            }
            window_start.copy_from_slice(&solver.x);
        }
    }
    None
}

/// The static equilibrium of a cloth without contacts, solved directly in f64: the positions
/// where the springs' forces (ke * (length - rest) along each edge, the energy that XPBD's
/// compliance 1/ke stands for) balance every free particle's weight, pinned particles held.
/// Bending is left out (the soft material's ke = 1 is five orders below the springs'). An
/// independent reference for the solver's drapes: no time steps, no iterations of XPBD.
pub struct StaticSolve {
    /// The equilibrium positions (cm).
    pub positions: Vec<[f64; 3]>,
    /// The largest |net force| / weight over the free particles at the solution.
    pub residual: f64,
    /// Newton steps taken.
    pub newton_steps: usize,
}

/// Newton's method with conjugate gradients on the springs' Hessian (its compressive part
/// dropped, so that it is positive semi-definite) and a backtracking line search on the energy,
/// from `start` (a drape of the scene: the sheet already sagged, its springs in tension).
pub fn static_equilibrium(
    cloth: &ClothScene,
    params: &crate::SimParams,
    start: &[V3],
) -> StaticSolve {
    let n = cloth.positions.len();
    let mass: Vec<f64> = crate::solver::particle_masses(cloth, params)
        .iter()
        .map(|&m| m as f64)
        .collect();
    let mut free = vec![true; n];
    for &i in &cloth.pinned {
        free[i as usize] = false;
    }
    let ke = params.spring_ke as f64;
    let g = -(params.gravity as f64);
    let springs: Vec<(usize, usize, f64)> = cloth
        .rest_lengths
        .iter()
        .map(|&(i, j, r)| (i as usize, j as usize, r as f64))
        .collect();
    let energy = |x: &[[f64; 3]]| -> f64 {
        let stretch: f64 = springs
            .iter()
            .map(|&(i, j, r)| 0.5 * ke * (dist64(x[i], x[j]) - r).powi(2))
            .sum();
        stretch + (0..n).map(|i| mass[i] * g * x[i][1]).sum::<f64>()
    };
    let gradient = |x: &[[f64; 3]]| -> Vec<[f64; 3]> {
        let mut gr: Vec<[f64; 3]> = (0..n).map(|i| [0.0, mass[i] * g, 0.0]).collect();
        for &(i, j, r) in &springs {
            let l = dist64(x[i], x[j]).max(1e-12);
            let f = ke * (l - r) / l;
            for k in 0..3 {
                let d = (x[i][k] - x[j][k]) * f;
                gr[i][k] += d;
                gr[j][k] -= d;
            }
        }
        for (gi, &fr) in gr.iter_mut().zip(&free) {
            if !fr {
                *gi = [0.0; 3];
            }
        }
        gr
    };
    let residual = |gr: &[[f64; 3]]| -> f64 {
        (0..n)
            .filter(|&i| free[i])
            .map(|i| {
                (gr[i][0].powi(2) + gr[i][1].powi(2) + gr[i][2].powi(2)).sqrt() / (mass[i] * g)
            })
            .fold(0.0, f64::max)
    };
    let mut x: Vec<[f64; 3]> = start.iter().map(|p| p.map(|c| c as f64)).collect();
    for &i in &cloth.pinned {
        x[i as usize] = cloth.positions[i as usize].map(|c| c as f64);
    }
    let mut newton_steps = 0;
    for _ in 0..200 {
        let gr = gradient(&x);
        if residual(&gr) < 1e-9 {
            break;
        }
        newton_steps += 1;
        let hessian_times = |p: &[[f64; 3]]| -> Vec<[f64; 3]> {
            let mut out = vec![[0.0; 3]; n];
            for &(i, j, r) in &springs {
                let d = [0, 1, 2].map(|k| x[i][k] - x[j][k]);
                let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-12);
                let u = d.map(|c| c / l);
                let dp = [0, 1, 2].map(|k| p[i][k] - p[j][k]);
                let along = u[0] * dp[0] + u[1] * dp[1] + u[2] * dp[2];
                let tension = (1.0 - r / l).max(0.0);
                for k in 0..3 {
                    let h = ke * (u[k] * along + tension * (dp[k] - u[k] * along));
                    out[i][k] += h;
                    out[j][k] -= h;
                }
            }
            for (o, &fr) in out.iter_mut().zip(&free) {
                if !fr {
                    *o = [0.0; 3];
                }
            }
            out
        };
        let step = conjugate_gradient(hessian_times, &gr, 400);
        let e0 = energy(&x);
        let slope: f64 = step
            .iter()
            .zip(&gr)
            .map(|(s, g)| s[0] * g[0] + s[1] * g[1] + s[2] * g[2])
            .sum();
        let mut t = 1.0;
        loop {
            let trial: Vec<[f64; 3]> = x
                .iter()
                .zip(&step)
                .map(|(p, s)| [0, 1, 2].map(|k| p[k] + t * s[k]))
                .collect();
            if energy(&trial) <= e0 + 1e-4 * t * slope || t < 1e-6 {
                x = trial;
                break;
            }
            t *= 0.5;
        }
    }
    let residual = residual(&gradient(&x));
    StaticSolve {
        positions: x,
        residual,
        newton_steps,
    }
}

fn dist64(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Solves H s = -g by conjugate gradients (`h` applies H), at most `max_iterations`.
fn conjugate_gradient(
    h: impl Fn(&[[f64; 3]]) -> Vec<[f64; 3]>,
    gradient: &[[f64; 3]],
    max_iterations: usize,
) -> Vec<[f64; 3]> {
    let dot = |a: &[[f64; 3]], b: &[[f64; 3]]| -> f64 {
        a.iter()
            .zip(b)
            .map(|(p, q)| p[0] * q[0] + p[1] * q[1] + p[2] * q[2])
            .sum()
    };
    let mut s = vec![[0.0; 3]; gradient.len()];
    let mut r: Vec<[f64; 3]> = gradient.iter().map(|g| g.map(|c| -c)).collect();
    let mut p = r.clone();
    let mut rr = dot(&r, &r);
    let stop = rr * 1e-12;
    for _ in 0..max_iterations {
        if rr <= stop {
            break;
        }
        let hp = h(&p);
        let php = dot(&p, &hp);
        if php <= 0.0 {
            break;
        }
        let a = rr / php;
        for k in 0..s.len() {
            for c in 0..3 {
                s[k][c] += a * p[k][c];
                r[k][c] -= a * hp[k][c];
            }
        }
        let rr_new = dot(&r, &r);
        let b = rr_new / rr;
        rr = rr_new;
        for k in 0..p.len() {
            for c in 0..3 {
                p[k][c] = r[k][c] + b * p[k][c];
            }
        }
    }
    if dot(&s, gradient) >= 0.0 {
        // not a descent direction (CG stopped at once): the gradient itself
        return gradient.iter().map(|g| g.map(|c| -c)).collect();
    }
    s
}
