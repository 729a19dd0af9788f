//! The XPBD cloth solver (CPU backend): one damped compliant projection per substep of stretch
//! springs, dihedral bending, body contacts and half-space attachments, summed Jacobi-style
//! (every constraint reads the same predicted positions), then a velocity clamp.
//!
//! Units: centimetres, seconds; gravity (0, -9.81, 0) cm/s² as GarmentCodeData (1/100 of real
//! gravity, with every stiffness tuned to it).

use rayon::prelude::*;

use crate::bvh::BodyBvh;
use crate::vec::*;

/// Solver settings (GarmentCodeData's defaults).
#[derive(Clone, Debug)]
pub struct SimParams {
    pub fps: f32,
    pub substeps: u32,
    /// Constraint projections per substep (GarmentCodeData: 1). With more, the XPBD
    /// multipliers accumulate over the iterations.
    pub iterations: u32,
    pub spring_ke: f32,
    pub spring_kd: f32,
    pub bend_ke: f32,
    pub bend_kd: f32,
    pub gravity: f32,
    /// Frames without gravity at the start (seams close, nothing falls).
    pub zero_gravity_frames: u32,
    pub damping: f32,
    pub damping_velocity: f32,
    /// Speed limit (cm/s): the main stabiliser while seams close.
    pub max_velocity: f32,
    pub body_thickness: f32,
    pub particle_radius: f32,
    pub contact_margin: f32,
    pub contact_relax: f32,
    pub friction: f32,
    /// Mass per cm² of fabric, and a base mass per particle.
    pub density: f32,
    pub base_mass: f32,
    /// Attachments are released at this frame.
    pub attachment_frames: u32,
    /// A vertex "moves" when it travels more than this in a frame (cm)...
    pub static_threshold: f32,
    /// ...and the drape is static when fewer than this fraction of vertices move.
    pub static_fraction: f32,
    pub max_frames: u32,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            fps: 60.0,
            substeps: 10,
            iterations: 1,
            spring_ke: 5e4,
            spring_kd: 10.0,
            bend_ke: 1.0,
            bend_kd: 10.0,
            gravity: -9.81,
            zero_gravity_frames: 10,
            damping: 0.25,
            damping_velocity: 0.0,
            max_velocity: 25.0,
            body_thickness: 0.25,
            particle_radius: 0.1,
            contact_margin: 0.2,
            contact_relax: 0.9,
            friction: 0.5,
            density: 1.0,
            base_mass: 0.1,
            attachment_frames: 400,
            static_threshold: 0.04,
            static_fraction: 0.015,
            max_frames: 2400,
        }
    }
}

/// Fabrics of increasing bending stiffness (GarmentCodeData's three property files).
pub const MATERIALS: [(&str, f32); 3] = [
    ("soft", 1.0),
    ("mid_bending", 100.0),
    ("minimal_bending", 500.0),
];

/// A one-sided half-space: `(x - point) . normal >= 0` is pulled towards, as a soft spring.
#[derive(Clone, Debug)]
pub struct Attachment {
    pub label: String,
    pub vertices: Vec<u32>,
    pub point: V3,
    pub normal: V3,
    pub ke: f32,
    pub kd: f32,
}

/// What to drape.
#[derive(Clone, Debug)]
pub struct ClothScene {
    /// Box mesh positions (cm).
    pub positions: Vec<V3>,
    pub faces: Vec<[u32; 3]>,
    /// Every mesh edge (i < j) with its rest length (cm).
    pub rest_lengths: Vec<(u32, u32, f32)>,
    pub attachments: Vec<Attachment>,
    /// Particles that collide with the body without its arms (skirts, trousers).
    pub ignore_arms: Vec<bool>,
}

/// Why a drape stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    Static,
    NotStatic,
}

/// Per-frame numbers.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameStats {
    pub frame: u32,
    /// Fraction of vertices that moved more than the static threshold.
    pub moving_fraction: f32,
    pub contacts: usize,
}

/// The state of a drape.
pub struct Solver<'a> {
    pub params: SimParams,
    pub x: Vec<V3>,
    pub(crate) v: Vec<V3>,
    pub(crate) w: Vec<f32>,
    pub(crate) springs: Vec<(u32, u32, f32)>,
    pub(crate) bends: Vec<[u32; 4]>,
    /// CSR: per particle, slots into `deltas` written by springs (2 per spring) and bends (4 per bend).
    pub(crate) slot_start: Vec<u32>,
    pub(crate) slots: Vec<u32>,
    pub(crate) deltas: Vec<V3>,
    /// Per particle: its attachments (index into `attachments`).
    pub(crate) attached: Vec<Vec<u32>>,
    pub(crate) attachments: Vec<Attachment>,
    pub(crate) ignore_arms: Vec<bool>,
    pub(crate) body: &'a BodyBvh,
    pub(crate) body_no_arms: Option<&'a BodyBvh>,
    /// Per particle contact for this frame: body point (pushed out by the thickness) and normal.
    pub(crate) contacts: Vec<Option<(V3, V3)>>,
    pub frame: u32,
    pub(crate) x_prev: Vec<V3>,
    pub(crate) v_pred: Vec<V3>,
    /// XPBD multipliers of springs and bends within a substep.
    lambdas: Vec<f32>,
}

impl<'a> Solver<'a> {
    pub fn new(
        scene: &ClothScene,
        body: &'a BodyBvh,
        body_no_arms: Option<&'a BodyBvh>,
        params: SimParams,
    ) -> Self {
        let n = scene.positions.len();
        // masses: base + density * a third of the rest area of every incident face
        let rest: std::collections::HashMap<(u32, u32), f32> = scene
            .rest_lengths
            .iter()
            .map(|&(i, j, l)| ((i, j), l))
            .collect();
        let len = |i: u32, j: u32| {
            rest.get(&(i.min(j), i.max(j))).copied().unwrap_or_else(|| {
                norm(sub(
                    scene.positions[i as usize],
                    scene.positions[j as usize],
                ))
            })
        };
        let mut mass = vec![params.base_mass; n];
        for f in &scene.faces {
            let (a, b, c) = (len(f[0], f[1]), len(f[1], f[2]), len(f[2], f[0]));
            let s = 0.5 * (a + b + c);
            let area = (s * (s - a) * (s - b) * (s - c)).max(0.0).sqrt();
            for &v in f {
                mass[v as usize] += params.density * area / 3.0;
            }
        }
        let w: Vec<f32> = mass.iter().map(|m| 1.0 / m).collect();
        let springs: Vec<(u32, u32, f32)> = scene.rest_lengths.clone();
        // bending elements: one per interior edge, (o0, o1, v0, v1)
        let mut edge_faces: std::collections::HashMap<(u32, u32), Vec<u32>> =
            std::collections::HashMap::new();
        for (fi, f) in scene.faces.iter().enumerate() {
            for e in 0..3 {
                let (a, b) = (f[e], f[(e + 1) % 3]);
                edge_faces
                    .entry((a.min(b), a.max(b)))
                    .or_default()
                    .push(fi as u32);
            }
        }
        let mut bends: Vec<[u32; 4]> = Vec::new();
        let mut keys: Vec<&(u32, u32)> = edge_faces.keys().collect();
        keys.sort();
        // bending switched off: no elements, no slots
        let keys = if params.bend_ke > 0.0 && params.bend_kd >= 0.0 {
            keys
        } else {
            Vec::new()
        };
        for k in keys {
            let fs = &edge_faces[k];
            if fs.len() != 2 {
                continue;
            }
            let opp = |f: &[u32; 3]| *f.iter().find(|&&v| v != k.0 && v != k.1).unwrap();
            let (f0, f1) = (&scene.faces[fs[0] as usize], &scene.faces[fs[1] as usize]);
            // v0 -> v1 in f0's winding
            let i0 = f0.iter().position(|&v| v == k.0).unwrap();
            let (v0, v1) = if f0[(i0 + 1) % 3] == k.1 {
                (k.0, k.1)
            } else {
                (k.1, k.0)
            };
            bends.push([opp(f0), opp(f1), v0, v1]);
        }
        // CSR of constraint slots per particle
        let total = springs.len() * 2 + bends.len() * 4;
        let mut count = vec![0u32; n + 1];
        for s in &springs {
            count[s.0 as usize + 1] += 1;
            count[s.1 as usize + 1] += 1;
        }
        for b in &bends {
            for &v in b {
                count[v as usize + 1] += 1;
            }
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut slots = vec![0u32; total];
        for (k, s) in springs.iter().enumerate() {
            for (e, &v) in [s.0, s.1].iter().enumerate() {
                slots[fill[v as usize] as usize] = (2 * k + e) as u32;
                fill[v as usize] += 1;
            }
        }
        let base = springs.len() * 2;
        for (k, b) in bends.iter().enumerate() {
            for (e, &v) in b.iter().enumerate() {
                slots[fill[v as usize] as usize] = (base + 4 * k + e) as u32;
                fill[v as usize] += 1;
            }
        }
        let mut attached = vec![Vec::new(); n];
        for (ai, a) in scene.attachments.iter().enumerate() {
            for &v in &a.vertices {
                attached[v as usize].push(ai as u32);
            }
        }
        Self {
            params,
            x: scene.positions.clone(),
            v: vec![[0.0; 3]; n],
            w,
            springs,
            bends,
            slot_start: count,
            slots,
            deltas: vec![[0.0; 3]; total],
            attached,
            attachments: scene.attachments.clone(),
            ignore_arms: scene.ignore_arms.clone(),
            body,
            body_no_arms,
            contacts: vec![None; n],
            frame: 0,
            x_prev: vec![[0.0; 3]; n],
            v_pred: vec![[0.0; 3]; n],
            lambdas: Vec::new(),
        }
    }

    pub fn springs(&self) -> usize {
        self.springs.len()
    }
    pub fn bends(&self) -> usize {
        self.bends.len()
    }

    /// Body contacts for the coming frame: every particle within the contact band of the
    /// thickened body (or inside it, within reach) gets its closest body point.
    pub(crate) fn collide(&mut self) {
        let p = &self.params;
        let reach = p.body_thickness + p.contact_margin + p.particle_radius + 2.0;
        let band = p.contact_margin + p.particle_radius;
        let (body, no_arms, ignore) = (self.body, self.body_no_arms, &self.ignore_arms);
        let thickness = p.body_thickness;
        self.contacts = self
            .x
            .par_iter()
            .enumerate()
            .map(|(i, &x)| {
                let b = if ignore[i] {
                    no_arms.unwrap_or(body)
                } else {
                    body
                };
                let c = b.closest(x, reach)?;
                let d = c.distance - thickness;
                (d < band).then(|| (sub(x, scale(c.normal, d)), c.normal))
            })
            .collect();
    }

    /// One frame: contacts, then `substeps` substeps. Returns how much moved.
    pub fn step_frame(&mut self) -> FrameStats {
        self.collide();
        let start = self.x.clone();
        let dt = 1.0 / (self.params.fps * self.params.substeps as f32);
        let gravity = if self.frame < self.params.zero_gravity_frames {
            0.0
        } else {
            self.params.gravity
        };
        let attach = self.frame < self.params.attachment_frames && !self.attachments.is_empty();
        for _ in 0..self.params.substeps {
            self.substep(dt, gravity, attach);
        }
        self.frame += 1;
        frame_stats(
            self.frame,
            &self.x,
            &start,
            self.params.static_threshold,
            &self.contacts,
        )
    }

    fn substep(&mut self, dt: f32, gravity: f32, attach: bool) {
        let p = self.params.clone();
        // 1. integrate with damping and the speed limit
        self.x_prev.copy_from_slice(&self.x);
        let (x, v, w, vp) = (&mut self.x, &self.v, &self.w, &mut self.v_pred);
        x.par_iter_mut()
            .zip(vp.par_iter_mut())
            .enumerate()
            .for_each(|(i, (xi, vpi))| {
                let mut vel = v[i];
                if w[i] > 0.0 {
                    vel[1] += gravity * dt;
                }
                let s = norm(vel);
                if p.damping > 0.0 && s > p.damping_velocity {
                    vel = scale(vel, (-p.damping * s * dt).exp());
                }
                if p.max_velocity > 0.0 && s > p.max_velocity {
                    vel = scale(vel, p.max_velocity / s);
                }
                *vpi = vel;
                *xi = add(*xi, scale(vel, dt));
            });
        let ns = self.springs.len();
        self.lambdas.clear();
        self.lambdas.resize(ns + self.bends.len(), 0.0);
        for _ in 0..p.iterations.max(1) {
            self.project(dt, attach, &p);
        }
        // 4. velocities from the motion of the substep, and the speed limit
        let x_prev = &self.x_prev;
        let max_v = p.max_velocity;
        self.x
            .par_iter_mut()
            .zip(self.v.par_iter_mut())
            .enumerate()
            .for_each(|(i, (xn, vel))| {
                *vel = scale(sub(*xn, x_prev[i]), 1.0 / dt);
                let s = norm(*vel);
                if max_v > 0.0 && s > max_v {
                    *vel = scale(*vel, max_v / s);
                    *xn = add(x_prev[i], scale(*vel, dt));
                }
            });
    }

    /// One constraint projection: springs and bending write their corrections into their
    /// slots (accumulating their multipliers), then every particle gathers its slots, its body
    /// contact and its attachments.
    fn project(&mut self, dt: f32, attach: bool, p: &SimParams) {
        let xs = &self.x;
        let vp = &self.v_pred;
        let w = &self.w;
        let (lambda_s, lambda_b) = self.lambdas.split_at_mut(self.springs.len());
        let (alpha_s, gamma_s) = (
            1.0 / (p.spring_ke * dt * dt),
            p.spring_kd / (p.spring_ke * dt),
        );
        let (spring_deltas, bend_deltas) = self.deltas.split_at_mut(self.springs.len() * 2);
        spring_deltas
            .par_chunks_mut(2)
            .zip(self.springs.par_iter())
            .zip(lambda_s.par_iter_mut())
            .for_each(|((out, &(i, j, rest)), lambda)| {
                let (i, j) = (i as usize, j as usize);
                let d = sub(xs[i], xs[j]);
                let l = norm(d);
                out[0] = [0.0; 3];
                out[1] = [0.0; 3];
                if l <= 0.0 {
                    return;
                }
                let n = scale(d, 1.0 / l);
                let c = l - rest;
                let damp = gamma_s * dt * dot(n, sub(vp[i], vp[j]));
                let den = (1.0 + gamma_s) * (w[i] + w[j]) + alpha_s;
                let dl = -(c + alpha_s * *lambda + damp) / den;
                *lambda += dl;
                out[0] = scale(n, w[i] * dl);
                out[1] = scale(n, -w[j] * dl);
            });
        let bend_on = p.bend_ke > 0.0 && p.bend_kd >= 0.0;
        let (alpha_b, gamma_b) = (1.0 / (p.bend_ke * dt * dt), p.bend_kd / (p.bend_ke * dt));
        bend_deltas
            .par_chunks_mut(4)
            .zip(self.bends.par_iter())
            .zip(lambda_b.par_iter_mut())
            .for_each(|((out, b), lambda)| {
                for o in out.iter_mut() {
                    *o = [0.0; 3];
                }
                if !bend_on {
                    return;
                }
                let [x1, x2, x3, x4] = b.map(|k| xs[k as usize]);
                let n1 = cross(sub(x3, x1), sub(x4, x1));
                let n2 = cross(sub(x4, x2), sub(x3, x2));
                let (l1, l2) = (norm(n1), norm(n2));
                let e = sub(x4, x3);
                let le = norm(e);
                if l1 < 1e-6 || l2 < 1e-6 || le < 1e-6 {
                    return;
                }
                let (n1, n2) = (scale(n1, 1.0 / l1), scale(n2, 1.0 / l2));
                let eh = scale(e, 1.0 / le);
                let theta = acos(dot(n1, n2));
                let s = -dot(cross(n1, n2), e).signum();
                let g1 = scale(n1, s * le);
                let g2 = scale(n2, s * le);
                let g3 = scale(
                    add(
                        scale(n1, dot(sub(x1, x4), eh)),
                        scale(n2, dot(sub(x2, x4), eh)),
                    ),
                    s,
                );
                let g4 = scale(
                    add(
                        scale(n1, dot(sub(x3, x1), eh)),
                        scale(n2, dot(sub(x3, x2), eh)),
                    ),
                    s,
                );
                let g = [g1, g2, g3, g4];
                let ww = b.map(|k| w[k as usize]);
                let mut den = 0.0;
                let mut vdot = 0.0;
                for k in 0..4 {
                    den += ww[k] * dot(g[k], g[k]);
                    vdot += dot(g[k], vp[b[k] as usize]);
                }
                let den = (1.0 + gamma_b) * den + alpha_b;
                if den <= 0.0 {
                    return;
                }
                let dl = -(theta + alpha_b * *lambda + gamma_b * dt * vdot) / den;
                *lambda += dl;
                for k in 0..4 {
                    out[k] = scale(g[k], ww[k] * dl);
                }
            });
        // 3. gather per particle: constraints, contacts, attachments; then the speed limit
        let deltas = &self.deltas;
        let (slot_start, slots) = (&self.slot_start, &self.slots);
        let (contacts, attached, attachments) = (&self.contacts, &self.attached, &self.attachments);
        let mu = p.friction;
        let (r, relax) = (p.particle_radius, p.contact_relax);
        let mut new_x = vec![[0.0f32; 3]; xs.len()];
        new_x.par_iter_mut().enumerate().for_each(|(i, nx)| {
            let mut d = [0.0f32; 3];
            for &s in &slots[slot_start[i] as usize..slot_start[i + 1] as usize] {
                d = add(d, deltas[s as usize]);
            }
            if let Some((b, n)) = contacts[i] {
                let c = dot(n, sub(xs[i], b)) - r;
                if c < 0.0 {
                    let vt = sub(vp[i], scale(n, dot(n, vp[i])));
                    let lt = norm(vt);
                    let lf = (mu * c).max(-lt * dt);
                    let df = if lt > 0.0 {
                        scale(vt, lf / lt)
                    } else {
                        [0.0; 3]
                    };
                    d = add(d, scale(sub(df, scale(n, c)), relax));
                }
            }
            if attach {
                for &a in &attached[i] {
                    let a = &attachments[a as usize];
                    let c = dot(sub(xs[i], a.point), a.normal);
                    if c < 0.0 && a.ke > 0.0 {
                        let alpha = 1.0 / (a.ke * dt * dt);
                        let gamma = a.kd / (a.ke * dt);
                        let den = (1.0 + gamma) * w[i] * dot(a.normal, a.normal) + alpha;
                        let dl = -(c + gamma * dt * dot(a.normal, vp[i])) / den;
                        d = add(d, scale(a.normal, w[i] * dl));
                    }
                }
            }
            *nx = add(xs[i], d);
        });
        self.x = new_x;
    }

    /// Runs frames until static (after the attachments are released and gravity is on) or the
    /// frame limit, or until `stop` says so.
    pub fn run(&mut self, stop: impl FnMut(&FrameStats) -> bool) -> (Outcome, Vec<FrameStats>) {
        let (params, attached, start) = (
            self.params.clone(),
            !self.attachments.is_empty(),
            self.frame,
        );
        drive(&params, attached, start, stop, || {
            let st = self.step_frame();
            (st, self.x.iter().all(|p| p.iter().all(|c| c.is_finite())))
        })
    }

    /// Relative stretch residual of the springs: (rms, max) of (length - rest) / rest.
    pub fn stretch_residual(&self) -> (f32, f32) {
        let (mut s2, mut mx) = (0.0f64, 0.0f32);
        for &(i, j, rest) in &self.springs {
            let e = (norm(sub(self.x[i as usize], self.x[j as usize])) - rest) / rest.max(1e-6);
            s2 += (e as f64) * (e as f64);
            mx = mx.max(e.abs());
        }
        (((s2 / self.springs.len().max(1) as f64).sqrt()) as f32, mx)
    }

    /// Smallest signed distance of a particle to the body surface (cm) and the count inside.
    pub fn body_clearance(&self) -> (f32, usize) {
        let res: Vec<f32> = self
            .x
            .par_iter()
            .map(|&x| self.body.closest(x, 50.0).map_or(50.0, |c| c.distance))
            .collect();
        let inside = res.iter().filter(|&&d| d < 0.0).count();
        (res.iter().cloned().fold(f32::INFINITY, f32::min), inside)
    }

    pub fn all_finite(&self) -> bool {
        self.x
            .iter()
            .chain(&self.v)
            .all(|p| p.iter().all(|c| c.is_finite()))
    }
}

/// The frame loop of both backends: `step` runs one frame and says whether every position is
/// still finite; the drape ends static, at the frame limit, on a non-finite position or when
/// `stop` says so.
pub(crate) fn drive(
    params: &SimParams,
    has_attachments: bool,
    start_frame: u32,
    mut stop: impl FnMut(&FrameStats) -> bool,
    mut step: impl FnMut() -> (FrameStats, bool),
) -> (Outcome, Vec<FrameStats>) {
    let min_frames = if has_attachments {
        params.attachment_frames + 5
    } else {
        params.zero_gravity_frames + 5
    };
    let mut history = Vec::new();
    let mut frame = start_frame;
    while frame < params.max_frames {
        let (st, finite) = step();
        frame = st.frame;
        history.push(st);
        if !finite {
            break;
        }
        if frame >= min_frames && st.moving_fraction < params.static_fraction {
            return (Outcome::Static, history);
        }
        if stop(&st) {
            break;
        }
    }
    (Outcome::NotStatic, history)
}

/// A frame's numbers: how many vertices moved more than `threshold` (largest coordinate change)
/// since `start`, and how many are in contact.
pub(crate) fn frame_stats(
    frame: u32,
    x: &[V3],
    start: &[V3],
    threshold: f32,
    contacts: &[Option<(V3, V3)>],
) -> FrameStats {
    let moving = x
        .par_iter()
        .zip(start)
        .filter(|(a, b)| {
            let d = sub(**a, **b);
            d[0].abs().max(d[1].abs()).max(d[2].abs()) > threshold
        })
        .count();
    FrameStats {
        frame,
        moving_fraction: moving as f32 / x.len().max(1) as f32,
        contacts: contacts.iter().flatten().count(),
    }
}
