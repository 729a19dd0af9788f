//! The XPBD cloth solver (CPU backend): one damped compliant projection per substep of stretch
//! springs, dihedral bending, body contacts and half-space attachments, summed Jacobi-style
//! (every constraint reads the same predicted positions), then a velocity clamp.
//!
//! Units: centimetres, seconds; gravity (0, -9.81, 0) cm/s² as GarmentCodeData (1/100 of real
//! gravity, with every stiffness tuned to it).

use rayon::prelude::*;

use crate::bvh::BodyBvh;
use crate::kernels::{Blocks, Coefficients, Integration, Predicted};
use crate::lanes::P4;
use crate::lanes::{F8, LANES};
use crate::selfcontact::{
    Around, SelfContacts, SelfRecord, SelfSettings, SelfTopology, KIND_DRAG, NO_PART,
};
use crate::vec::*;

/// Solver settings (GarmentCodeData's defaults).
#[derive(Clone, Debug)]
pub struct SimParams {
    /// Frames per second of simulated time (a frame is 1 / fps s).
    pub fps: f32,
    /// XPBD substeps per frame.
    pub substeps: u32,
    /// Constraint projections per substep (GarmentCodeData: 1). With more, the XPBD
    /// multipliers accumulate over the iterations.
    pub iterations: u32,
    /// Stretch springs' stiffness and damping (XPBD compliance 1 / (ke dt²)).
    pub spring_ke: f32,
    /// See `spring_ke`.
    pub spring_kd: f32,
    /// Dihedral bending's stiffness and damping (the material's `bend_ke`).
    pub bend_ke: f32,
    /// See `bend_ke`.
    pub bend_kd: f32,
    /// Gravity along y (cm/s², negative: down; GarmentCodeData's -9.81, see the module's units).
    pub gravity: f32,
    /// Frames without gravity at the start (seams close, nothing falls).
    pub zero_gravity_frames: u32,
    /// Quadratic damping (GarmentCodeData's): every velocity v shrinks by exp(-damping |v| dt)
    /// per substep...
    pub damping: f32,
    /// ...when its speed is above this (cm/s; 0: always).
    pub damping_velocity: f32,
    /// Linear damping (1/s): every velocity also shrinks by exp(-rate * dt) per substep, so that
    /// slow swings die out (the quadratic damping above fades with the speed). It does not move
    /// the static state. 0: none, as GarmentCodeData. An experiment switch, off by default.
    pub linear_damping: f32,
    /// Speed limit (cm/s): the main stabiliser while seams close.
    pub max_velocity_cm_s: f32,
    /// The body surface is pushed out by this for the contacts (cm).
    pub body_thickness: f32,
    /// Particles are kept this far off the thickened body surface (cm).
    pub particle_radius: f32,
    /// A contact is made for a particle this much farther off than `particle_radius` (cm).
    pub contact_margin: f32,
    /// The share of a body contact's correction applied per substep.
    pub contact_relax: f32,
    /// Friction coefficient of the body contacts.
    pub friction: f32,
    /// Mass per cm² of fabric, and a base mass per particle.
    pub density: f32,
    /// See `density`.
    pub base_mass: f32,
    /// Attachments are released at this frame at the latest.
    pub attachment_frames: u32,
    /// Attachments are released as soon as the garment is static under them (after the
    /// gravity-free frames), instead of at `attachment_frames` (GarmentCodeData: always there);
    /// the drape then has to be static again, at least 5 frames after the release.
    pub release_when_static: bool,
    /// A vertex "moves" when it travels more than this in a frame (cm)...
    pub static_threshold: f32,
    /// ...and the drape is static when fewer than this fraction of vertices move.
    pub static_fraction: f32,
    /// A drape released (or without attachments) also ends, [`Outcome::Settled`], when over a
    /// window of this many frames fewer than `static_fraction` of its vertices have moved more
    /// than `rest_cm` from where they were at the window's start (0: never). A mesh that
    /// jitters in place is at rest by this test while never static; one that slides or creeps,
    /// however slowly, is not. A coarse drape's end, where the garment itself settles the rest.
    pub rest_window_frames: u32,
    /// The distance a vertex may have moved over a rest window (largest coordinate change, cm).
    pub rest_cm: f32,
    /// The drape ends at this frame at the latest (not static).
    pub max_frames: u32,
    /// Garment–garment contacts (point–triangle and edge–edge) with the intersection filter.
    pub self_collision: bool,
    /// Distance kept between garment layers (cm; GarmentCodeData: twice the particle radius).
    pub self_thickness: f32,
    /// Self contacts are made for pairs that may come within thickness + this in a frame.
    pub self_margin: f32,
    /// Regions of the garment that crossing edges cut off from the rest (a fold pushed through
    /// a layer) are pushed back through it, up to this share of the vertices per region
    /// (0: none, as GarmentCodeData).
    pub untangle_share: f32,
    /// A tangled particle is dragged onto its own body part when farther from it than this (cm).
    pub drag_margin: f32,
    /// The self-contact search also keeps pairs this much farther apart (cm), and its contacts
    /// serve the following frames until some particle may have closed half of it.
    pub self_slack: f32,
    /// The self-contact search is made again only around the particles that may have come into
    /// reach of a pair it left out ("hot"), keeping its other contacts; false: every search
    /// covers the whole garment. Its searches keep the edge–edge pairs whose closest points are
    /// at an end (they can slide past it without either edge becoming hot; left out, they
    /// were the contacts it missed). Off by default: it is no cheaper on the garments that
    /// cost most (half or more of their particles are hot in a frame, which makes most faces,
    /// and most of the tree, hot; docs/drapes/speed.md).
    pub search_around_hot: bool,
    /// Experiment switches (GARMENTGEN_SIM_OVERRIDES): lift edges only near sharp features;
    /// self-contact corrections scattered per contact (false: gathered per particle).
    pub lift_near_sharp_only: bool,
    /// See `lift_near_sharp_only`.
    pub scatter_self_contacts: bool,
    /// A garment whose box mesh starts with more garment edges through the garment than this
    /// (long sleeves through the bodice's seam triangles, many layers stacked) drapes with
    /// GarmentCodeData's self contacts: moving only the point, applied with the other
    /// corrections (held contacts would keep such tangles from coming apart). As in every
    /// garment, only the box mesh's own tangles are exempt from contacts, not the crossings
    /// that the drape makes (GarmentCodeData exempts every crossing, and they spread).
    pub tangled_start_edges: usize,
}

impl SimParams {
    /// The factor every velocity is multiplied by per substep of `dt` for the linear damping
    /// (1: none).
    pub fn linear_damping_factor(&self, dt: f32) -> f32 {
        (-self.linear_damping.max(0.0) * dt).exp()
    }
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
            linear_damping: 0.0,
            max_velocity_cm_s: 25.0,
            body_thickness: 0.25,
            particle_radius: 0.1,
            contact_margin: 0.2,
            contact_relax: 0.9,
            friction: 0.5,
            density: 1.0,
            base_mass: 0.1,
            attachment_frames: 400,
            release_when_static: false,
            static_threshold: 0.04,
            static_fraction: 0.015,
            rest_window_frames: 0,
            rest_cm: 0.5,
            max_frames: 2400,
            self_collision: true,
            untangle_share: 0.05,
            self_thickness: 0.2,
            self_margin: 0.05,
            drag_margin: 0.2,
            self_slack: 0.15,
            tangled_start_edges: 50,
            search_around_hot: false,
            lift_near_sharp_only: true,
            scatter_self_contacts: true,
        }
    }
}

/// A one-sided half-space: `(x - point) . normal >= 0` is pulled towards, as a soft spring.
#[derive(Clone, Debug)]
pub struct Attachment {
    /// The box mesh's edge label it holds (lower_interface, left_collar, ...).
    pub label: String,
    /// The particles it holds.
    pub vertices: Vec<u32>,
    /// A point on the half-space's plane (cm).
    pub point: V3,
    /// The plane's unit normal, towards the allowed side.
    pub normal: V3,
    /// The spring's stiffness and damping.
    pub ke: f32,
    /// See `ke`.
    pub kd: f32,
}

/// What to drape.
#[derive(Clone, Debug)]
pub struct ClothScene {
    /// Box mesh positions (cm).
    pub positions: Vec<V3>,
    /// Triangles (indices into `positions`).
    pub faces: Vec<[u32; 3]>,
    /// Every mesh edge (i < j) with its rest length (cm).
    pub rest_lengths: Vec<(u32, u32, f32)>,
    /// Half-spaces that hold labelled edges until they are released.
    pub attachments: Vec<Attachment>,
    /// Particles that collide with the body without its arms (skirts, trousers).
    pub ignore_arms: Vec<bool>,
    /// Particles held where they start (infinite mass: no gravity, no corrections, no body
    /// contacts); the test scenes' pinned edges. Garments have none.
    pub pinned: Vec<u32>,
}

impl ClothScene {
    /// A garment without seams: every edge of `faces` with its length in `positions` as the
    /// rest length; no attachments, colliding with the whole body.
    pub fn from_mesh(positions: Vec<V3>, faces: Vec<[u32; 3]>) -> Self {
        let mut edges: Vec<(u32, u32)> = faces
            .iter()
            .flat_map(|t| (0..3).map(move |e| (t[e].min(t[(e + 1) % 3]), t[e].max(t[(e + 1) % 3]))))
            .collect();
        edges.sort_unstable();
        edges.dedup();
        let rest_lengths = edges
            .iter()
            .map(|&(a, b)| {
                (
                    a,
                    b,
                    norm(sub(positions[a as usize], positions[b as usize])),
                )
            })
            .collect();
        let n = positions.len();
        Self {
            positions,
            faces,
            rest_lengths,
            attachments: Vec::new(),
            ignore_arms: vec![false; n],
            pinned: Vec::new(),
        }
    }
}

/// The body parts as drag targets for tangled garment panels (indexed by
/// [`crate::selfcontact::BODY_PARTS`]: body, left arm, right arm; both legs share one mesh):
/// GarmentCodeData's reference meshes, each part's faces alone.
pub struct PartMeshes {
    /// The trunk (with the head and neck).
    pub body: Option<BodyBvh>,
    /// The left arm.
    pub left_arm: Option<BodyBvh>,
    /// The right arm.
    pub right_arm: Option<BodyBvh>,
    /// Both legs.
    pub legs: Option<BodyBvh>,
}

impl PartMeshes {
    fn of(&self, part: u8) -> Option<&BodyBvh> {
        match part {
            0 => self.body.as_ref(),
            1 => self.left_arm.as_ref(),
            2 => self.right_arm.as_ref(),
            3 | 4 => self.legs.as_ref(),
            _ => None,
        }
    }
}

/// Why a drape stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Fewer than `static_fraction` of the vertices moved more than `static_threshold` in
    /// its last frame (GarmentCodeData's static equilibrium).
    Static,
    /// Not static, but at rest over a window of `rest_window_frames` (only with it set).
    Settled,
    /// Neither by its frame limit (or it was stopped).
    NotStatic,
}

/// Per-frame numbers.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameStats {
    /// The frame's number (from 1, within its solver run).
    pub frame: u32,
    /// Fraction of vertices that moved more than the static threshold.
    pub moving_fraction: f32,
    /// Particles in contact with the body.
    pub contacts: usize,
    /// Particles the contact search had to look at (the others were provably out of reach).
    pub searched: usize,
    /// Wall time of the frame's contact search (s).
    pub contact_search_s: f32,
    /// Self-collision: garment edges through garment triangles, point–triangle and edge–edge
    /// contacts, particles dragged towards their body part, particles of cut-off regions pushed
    /// back; and the search's wall time (s).
    pub crossing_edges: usize,
    /// See `crossing_edges`.
    pub point_triangle: usize,
    /// See `crossing_edges`.
    pub edge_edge: usize,
    /// See `crossing_edges`.
    pub dragged: usize,
    /// See `crossing_edges`.
    pub untangling: usize,
    /// See `crossing_edges`.
    pub self_search_s: f32,
    /// Particles the self-contact search was made around: all for a full search, the hot ones
    /// for a search around them, none when the last search still served.
    pub self_searched: usize,
    /// Wall time of the whole frame, searches included (s; set by the frame loop).
    pub frame_s: f32,
    /// At the end of a rest window (`rest_window_frames`, released): the fraction of vertices
    /// that moved more than `rest_cm` over it.
    pub window_moving_fraction: Option<f32>,
}

/// The state of a drape.
pub struct Solver<'a> {
    /// Its settings (read at every frame: a change applies from the next).
    pub params: SimParams,
    /// Particle positions (cm).
    pub x: Vec<V3>,
    pub(crate) v: Vec<V3>,
    pub(crate) w: Vec<f32>,
    pub(crate) springs: Vec<(u32, u32, f32)>,
    pub(crate) bends: Vec<[u32; 4]>,
    /// The garment's triangles (for the intersection counts).
    faces: Vec<[u32; 3]>,
    /// The springs and bends in SIMD lane blocks (the CPU backend's layout).
    blocks: Blocks,
    /// Per worker: the sum of the corrections of its share of the constraints.
    acc: Vec<Vec<P4>>,
    /// Per particle: the sum of its self-contact corrections and their weights.
    contact_acc: Vec<(V3, f32)>,
    /// Per particle: its attachments (index into `attachments`).
    pub(crate) attached: Vec<Vec<u32>>,
    pub(crate) attachments: Vec<Attachment>,
    pub(crate) ignore_arms: Vec<bool>,
    pub(crate) body: &'a BodyBvh,
    pub(crate) body_no_arms: Option<&'a BodyBvh>,
    /// Per particle contact for this frame: body point (pushed out by the thickness) and normal.
    pub(crate) contacts: Vec<Option<(V3, V3)>>,
    /// Per particle in contact: whether its closest body face is near a sharp feature (only
    /// there can an edge with both ends outside cut through the body).
    near_sharp: Vec<bool>,
    /// Per particle: the body face it was last closest to (`u32::MAX`: none), where its next
    /// contact search starts.
    last_face: Vec<u32>,
    /// Frames run so far.
    pub frame: u32,
    /// The frame the attachments were released at before `attachment_frames` (the garment
    /// was static under them); None while they hold or when released by the frame limit.
    pub released_at: Option<u32>,
    /// The current rest window (`rest_window_frames`): the frame it started at and the
    /// positions then; None while the attachments hold or without a window.
    rest_window: Option<(u32, Vec<V3>)>,
    /// Within a frame, packed for the kernels and padded to a multiple of eight particles:
    /// positions with inverse masses, velocities, velocities predicted at the substep start,
    /// positions at the substep start.
    xw: Vec<P4>,
    v4: Vec<P4>,
    v_pred: Vec<P4>,
    x_prev: Vec<P4>,
    /// This frame's contacts: (particle, body point pushed out by the thickness, normal).
    contact_list: Vec<(u32, V3, V3)>,
    /// (particle, attachment) pairs.
    attach_list: Vec<(u32, u32)>,
    /// XPBD multipliers of the spring and bend blocks within a substep.
    lambda_s: Vec<F8>,
    lambda_b: Vec<F8>,
    /// Per particle: its signed distance to the body when it was last probed, at `probe_at`
    /// (-infinity before the first search). The contact search skips particles outside the body
    /// that cannot have come within reach since.
    clearance: Vec<f32>,
    probe_at: Vec<V3>,
    self_topology: SelfTopology,
    /// Per particle: its body part (`NO_PART`: none) and the parts' meshes to drag it onto.
    parts: Vec<u8>,
    part_meshes: Option<&'a PartMeshes>,
    /// This frame's self contacts and drags, and the positions they were searched at.
    pub(crate) self_contacts: SelfContacts,
    self_searched_at: Option<Vec<V3>>,
    /// The last search's finds, which a search around the hot particles keeps for the others.
    self_finds: crate::selfcontact::RawFinds,
    /// Per particle: whether it is in a tangle the box mesh started with (on an edge through
    /// the garment, exempt from self contacts); None before the first search.
    tangles: Option<Vec<bool>>,
    /// The particles whose body contact this frame is an edge's lift off a sharp feature.
    lifted: Vec<u32>,
    /// Garment edges through the garment at the first search (the box mesh's tangles; see
    /// `SimParams::tangled_start_edges`); None before it.
    self_start_crossings: Option<usize>,
    /// The particles' neighbours along springs: `neighbour_list[neighbour_offsets[i]..]`.
    neighbour_offsets: Vec<u32>,
    neighbour_list: Vec<u32>,
}

/// Each particle's mass (g): the base mass plus the density times a third of the rest area of
/// every face around it (the area from the rest lengths).
pub fn particle_masses(scene: &ClothScene, params: &SimParams) -> Vec<f32> {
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
    let mut mass = vec![params.base_mass; scene.positions.len()];
    for f in &scene.faces {
        let (a, b, c) = (len(f[0], f[1]), len(f[1], f[2]), len(f[2], f[0]));
        let s = 0.5 * (a + b + c);
        let area = (s * (s - a) * (s - b) * (s - c)).max(0.0).sqrt();
        for &v in f {
            mass[v as usize] += params.density * area / 3.0;
        }
    }
    mass
}

impl<'a> Solver<'a> {
    /// A drape of `scene` on `body` (and `body_no_arms` for the particles that ignore the
    /// arms), at rest where the scene's positions are.
    pub fn new(
        scene: &ClothScene,
        body: &'a BodyBvh,
        body_no_arms: Option<&'a BodyBvh>,
        params: SimParams,
    ) -> Self {
        let n = scene.positions.len();
        let mass = particle_masses(scene, &params);
        let mut w: Vec<f32> = mass.iter().map(|m| 1.0 / m).collect();
        for &i in &scene.pinned {
            w[i as usize] = 0.0;
        }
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
        let mut attached = vec![Vec::new(); n];
        for (ai, a) in scene.attachments.iter().enumerate() {
            for &v in &a.vertices {
                attached[v as usize].push(ai as u32);
            }
        }
        let blocks = Blocks::new(&springs, &bends);
        let mut neighbour_offsets = vec![0u32; n + 1];
        for &(i, j, _) in &springs {
            neighbour_offsets[i as usize + 1] += 1;
            neighbour_offsets[j as usize + 1] += 1;
        }
        for i in 0..n {
            neighbour_offsets[i + 1] += neighbour_offsets[i];
        }
        let mut fill = neighbour_offsets.clone();
        let mut neighbour_list = vec![0u32; 2 * springs.len()];
        for &(i, j, _) in &springs {
            for (a, b) in [(i, j), (j, i)] {
                neighbour_list[fill[a as usize] as usize] = b;
                fill[a as usize] += 1;
            }
        }
        let padded = n.div_ceil(LANES) * LANES;
        let attach_list = attached
            .iter()
            .enumerate()
            .flat_map(|(i, list)| list.iter().map(move |&a| (i as u32, a)))
            .collect();
        Self {
            params,
            x: scene.positions.clone(),
            v: vec![[0.0; 3]; n],
            w,
            springs,
            bends,
            faces: scene.faces.clone(),
            blocks,
            acc: Vec::new(),
            contact_acc: Vec::new(),
            attached,
            attachments: scene.attachments.clone(),
            ignore_arms: scene.ignore_arms.clone(),
            body,
            body_no_arms,
            contacts: vec![None; n],
            near_sharp: vec![false; n],
            last_face: vec![u32::MAX; n],
            frame: 0,
            released_at: None,
            rest_window: None,
            xw: vec![[0.0; 4]; padded],
            v4: vec![[0.0; 4]; padded],
            v_pred: vec![[0.0; 4]; padded],
            x_prev: vec![[0.0; 4]; padded],
            contact_list: Vec::new(),
            attach_list,
            lambda_s: Vec::new(),
            lambda_b: Vec::new(),
            clearance: vec![f32::NEG_INFINITY; n],
            probe_at: scene.positions.clone(),
            self_topology: SelfTopology::new(&scene.positions, &scene.faces),
            parts: vec![NO_PART; n],
            part_meshes: None,
            self_contacts: SelfContacts::default(),
            self_searched_at: None,
            self_finds: Default::default(),
            tangles: None,
            lifted: Vec::new(),
            self_start_crossings: None,
            neighbour_offsets,
            neighbour_list,
        }
    }

    /// Gives the garment's body parts (per particle, `NO_PART` for none) and the meshes that
    /// tangled panels are dragged onto.
    pub fn with_body_parts(mut self, parts: Vec<u8>, meshes: &'a PartMeshes) -> Self {
        assert_eq!(parts.len(), self.x.len(), "one body part per particle");
        self.parts = parts;
        self.part_meshes = Some(meshes);
        self
    }

    /// Self contacts for the coming frame (none when self-collision is off), with the drag
    /// targets of tangled particles: the closest point of their own body part, for those
    /// outside the body and farther from that part than the drag margin. Returns the search's
    /// wall time and the particles it was made around.
    pub fn collide_self(&mut self) -> (f32, usize) {
        let t0 = std::time::Instant::now();
        let n = self.x.len();
        let p = &self.params;
        if !p.self_collision {
            self.self_contacts = crate::selfcontact::sorted(SelfContacts::default(), Vec::new(), n);
            return (0.0, 0);
        }
        let frame_dt = 1.0 / p.fps;
        let around = match self.hot_particles() {
            Some(hot) if hot.iter().all(|&h| !h) => return (t0.elapsed().as_secs_f32(), 0),
            Some(hot) if p.search_around_hot && 4 * hot.iter().filter(|&&h| h).count() <= n => {
                Some(hot)
            }
            _ => None,
        };
        let slack = if around.is_some() {
            1.5 * p.self_slack
        } else {
            p.self_slack
        };
        let settings = SelfSettings {
            thickness: p.self_thickness,
            margin: p.self_margin + slack,
            frame_dt,
            both_sides: !self.tangled_start(),
            untangle_share: p.untangle_share,
            keep_end_pairs: p.search_around_hot,
        };
        // GarmentCodeData's filter exempts every vertex of an edge through the garment from
        // contacts, so that tangles can come apart. Here only the tangles the box mesh starts
        // with are exempt, followed as they move (a crossing within two rings of one exempt at
        // the last search is exempt too): a crossing that the drape makes itself keeps its
        // contacts (exempt, its vertices would let the layers slide through each other, and
        // the crossing spread along the fold)
        let exempt = self.tangles.as_ref().map(|t| {
            let grow = |f: &[bool]| -> Vec<bool> {
                (0..n)
                    .map(|i| f[i] || self.neighbours(i).iter().any(|&j| f[j as usize]))
                    .collect()
            };
            grow(&grow(t))
        });
        let last = std::mem::take(&mut self.self_finds);
        let crate::selfcontact::SelfSearch {
            contacts: mut found,
            dragged,
            crossed,
            finds,
        } = crate::selfcontact::find_around(
            &self.self_topology,
            &self.x,
            &self.v,
            &self.parts,
            exempt.as_deref(),
            settings,
            around.as_deref().map(|hot| Around { hot, last: &last }),
        );
        self.self_finds = finds;
        if self.self_start_crossings.is_none() {
            self.self_start_crossings = Some(found.crossing_edges);
        }
        self.tangles = Some(match exempt {
            Some(e) => crossed.iter().zip(&e).map(|(&c, &e)| c && e).collect(),
            None => crossed,
        });
        let mut records = std::mem::take(&mut found.records);
        records.extend(self.drag_records(&dragged));
        self.self_contacts = crate::selfcontact::sorted(found, records, n);
        let searched = match (&mut self.self_searched_at, &around) {
            (Some(at), Some(hot)) => {
                let mut count = 0;
                for (i, _) in hot.iter().enumerate().filter(|(_, &h)| h) {
                    at[i] = self.x[i];
                    count += 1;
                }
                count
            }
            _ => {
                self.self_searched_at = Some(self.x.clone());
                n
            }
        };
        (t0.elapsed().as_secs_f32(), searched)
    }

    /// Per particle, whether it is hot for the coming self-contact search (None before the first
    /// search). A search keeps the pairs that may come within thickness + margin + slack in the
    /// coming frame. A pair it left out closes by at most the two particles' moves since their
    /// last search plus their reach in the coming frame: a particle whose move and reach exceed
    /// half the slack is hot; pairs of particles that are not hot cannot have come into reach,
    /// and the last search's contacts stand for them. So only the triangles with a hot corner
    /// need searching again (with `search_around_hot`, when at most a quarter of the particles
    /// are hot), with 1.5 times the slack: a particle that is not hot may still move up to the
    /// slack from where this search sees it. Tangles exempt from contacts and dragged
    /// particles are hot every frame (the filter and the drags follow them).
    fn hot_particles(&self) -> Option<Vec<bool>> {
        let at = self.self_searched_at.as_ref()?;
        let (slack, frame_dt) = (self.params.self_slack, 1.0 / self.params.fps);
        let mut hot: Vec<bool> = self
            .x
            .par_iter()
            .zip(at.par_iter())
            .zip(self.v.par_iter())
            .with_min_len(4096)
            .map(|((x, a), v)| 2.0 * (norm(sub(*x, *a)) + norm(*v) * frame_dt) > slack)
            .collect();
        if let Some(t) = &self.tangles {
            hot.iter_mut().zip(t).for_each(|(h, &t)| *h |= t);
        }
        let c = &self.self_contacts;
        for &i in &c.owners {
            let r = &c.records[c.offsets[i as usize] as usize..c.offsets[i as usize + 1] as usize];
            if r.iter().any(|r| r.kind == KIND_DRAG) {
                hot[i as usize] = true;
            }
        }
        Some(hot)
    }

    /// The drags of the particles marked `dragged`: each outside the body and farther than the
    /// drag margin from its own body part is pulled to that part's closest point.
    fn drag_records(&self, dragged: &[bool]) -> Vec<SelfRecord> {
        let Some(meshes) = self.part_meshes else {
            return Vec::new();
        };
        let (x, parts, clearance) = (&self.x, &self.parts, &self.clearance);
        let margin = self.params.drag_margin;
        (0..x.len())
            .into_par_iter()
            .filter(|&i| dragged[i] && clearance[i] > 0.0)
            .filter_map(|i| {
                let c = meshes.of(parts[i])?.closest(x[i], 1000.0)?;
                (norm(sub(c.point, x[i])) > margin).then_some(SelfRecord {
                    kind: KIND_DRAG,
                    own: i as u32,
                    a: 0,
                    b: 0,
                    c: 0,
                    f: c.point,
                })
            })
            .collect()
    }

    /// How many stretch springs (one per mesh edge).
    pub fn springs(&self) -> usize {
        self.springs.len()
    }
    /// How many bending constraints (one per inner edge).
    pub fn bends(&self) -> usize {
        self.bends.len()
    }

    /// Body contacts for the coming frame: every particle within the contact band of the
    /// thickened body, or inside the body at any depth (it is pushed out to the nearest surface
    /// point), gets its closest body point. The distance to a surface changes no faster than
    /// the point moves, so a particle outside the body whose last distance, less how far it
    /// moved since, still exceeds the contact band (it cannot have reached the band, nor
    /// crossed the surface) is not searched: it cannot be in contact, and skipping it changes
    /// nothing.
    pub fn collide(&mut self) -> (usize, f32) {
        let t0 = std::time::Instant::now();
        let p = &self.params;
        // a first search this far; a particle outside it is then searched up to its last
        // closest point, which is at most its last distance plus how far it moved away
        let probe = p.body_thickness + p.contact_margin + p.particle_radius + 4.0;
        let band = p.contact_margin + p.particle_radius;
        let (body, no_arms, ignore) = (self.body, self.body_no_arms, &self.ignore_arms);
        let thickness = p.body_thickness;
        let x = &self.x;
        let searched = self
            .contacts
            .par_iter_mut()
            .zip(self.clearance.par_iter_mut())
            .zip(self.probe_at.par_iter_mut())
            .zip(self.near_sharp.par_iter_mut())
            .zip(self.last_face.par_iter_mut())
            .enumerate()
            .with_min_len(256)
            .map(|(i, ((((contact, clear), at), sharp), last))| {
                let moved = norm(sub(x[i], *at));
                if *clear > 0.0 && *clear - moved > thickness + band {
                    *contact = None;
                    *sharp = false;
                    return 0;
                }
                let b = if ignore[i] {
                    no_arms.unwrap_or(body)
                } else {
                    body
                };
                // unknown (never searched): unbounded
                let bound = (clear.abs() + moved) * 1.0001 + 1e-4;
                *at = x[i];
                let found = b.closest_near(x[i], bound.min(probe), *last).or_else(|| {
                    (bound > probe)
                        .then(|| b.closest_near(x[i], bound, *last))
                        .flatten()
                });
                let Some(c) = found else {
                    // no body at all within reach (an empty collider)
                    *clear = f32::INFINITY;
                    *contact = None;
                    *sharp = false;
                    return 1;
                };
                *clear = c.distance;
                *sharp = b.near_sharp(c.face);
                *last = c.face;
                let d = c.distance - thickness;
                *contact = (c.distance < 0.0 || d < band)
                    .then(|| (sub(x[i], scale(c.normal, d)), c.normal));
                1
            })
            .sum::<usize>();
        // a garment edge across a sharp body feature (toes, fingers, the rim of a sole) can
        // cut through it with both ends outside: its ends then keep off the plane of the body
        // point nearest the edge's middle, which lifts the whole edge off the feature. Only an
        // edge with an end in contact near such a feature can (see bvh::SHARP_RADIUS)
        let (contacts, sharp) = (&self.contacts, &self.near_sharp);
        let sharp_only = p.lift_near_sharp_only;
        let fixes: Vec<(u32, u32, V3, V3)> = self
            .springs
            .par_iter()
            .with_min_len(1024)
            .filter_map(|&(i, j, _)| {
                let (iu, ju) = (i as usize, j as usize);
                if contacts[iu].is_none() && contacts[ju].is_none() {
                    return None;
                }
                if sharp_only && !sharp[iu] && !sharp[ju] {
                    return None;
                }
                let b = if ignore[iu] || ignore[ju] {
                    no_arms.unwrap_or(body)
                } else {
                    body
                };
                if b.segment_crossings(x[iu], x[ju], [u32::MAX; 2]) == 0 {
                    return None;
                }
                let m = scale(add(x[iu], x[ju]), 0.5);
                let c = b.closest(m, 1000.0)?;
                // only an edge lying across the feature, both ends in front of it (an edge
                // through a finger has an end behind it, which is not to jump over)
                let behind = |k: usize| dot(c.normal, sub(x[k], c.point)) < -EDGE_LIFT;
                if behind(iu) || behind(ju) {
                    return None;
                }
                let plane = sub(m, scale(c.normal, c.distance - thickness));
                Some((i, j, plane, c.normal))
            })
            .collect();
        self.lifted.clear();
        for (i, j, plane, n) in fixes {
            self.contacts[i as usize] = Some((plane, n));
            self.contacts[j as usize] = Some((plane, n));
            self.lifted.extend([i, j]);
        }
        // pinned particles stay where they are
        for (c, &w) in self.contacts.iter_mut().zip(&self.w) {
            if w == 0.0 {
                *c = None;
            }
        }
        self.contact_list.clear();
        self.contact_list.extend(
            self.contacts
                .iter()
                .enumerate()
                .filter_map(|(i, c)| c.map(|(b, n)| (i as u32, b, n))),
        );
        (searched, t0.elapsed().as_secs_f32())
    }

    /// One frame: contacts, then `substeps` substeps. Returns how much moved.
    pub fn step_frame(&mut self) -> FrameStats {
        let (searched, contact_search_s) = self.collide();
        let (self_search_s, self_searched) = self.collide_self();
        let start = self.x.clone();
        let dt = 1.0 / (self.params.fps * self.params.substeps as f32);
        let gravity = if self.frame < self.params.zero_gravity_frames {
            0.0
        } else {
            self.params.gravity
        };
        let attach = self.attachments_hold();
        for (i, (x, v)) in self.x.iter().zip(&self.v).enumerate() {
            self.xw[i] = [x[0], x[1], x[2], self.w[i]];
            self.v4[i] = [v[0], v[1], v[2], 0.0];
        }
        for _ in 0..self.params.substeps {
            self.substep(dt, gravity, attach);
        }
        for (i, (x, v)) in self.x.iter_mut().zip(self.v.iter_mut()).enumerate() {
            x.copy_from_slice(&self.xw[i][..3]);
            v.copy_from_slice(&self.v4[i][..3]);
        }
        self.frame += 1;
        let window_moving_fraction = self.observe_rest_window();
        FrameStats {
            searched,
            contact_search_s,
            self_search_s,
            crossing_edges: self.self_contacts.crossing_edges,
            point_triangle: self.self_contacts.point_triangle,
            edge_edge: self.self_contacts.edge_edge,
            dragged: self.self_contacts.dragged,
            untangling: self.self_contacts.untangling,
            self_searched,
            window_moving_fraction,
            ..frame_stats(
                self.frame,
                &self.x,
                &start,
                self.params.static_threshold,
                &self.contacts,
            )
        }
    }

    fn substep(&mut self, dt: f32, gravity: f32, attach: bool) {
        let p = self.params.clone();
        // 1. integrate with damping and the speed limit
        let k = Integration {
            dt,
            gravity,
            damping: p.damping,
            damping_velocity: p.damping_velocity,
            linear_factor: p.linear_damping_factor(dt),
            max_velocity_cm_s: p.max_velocity_cm_s,
        };
        self.xw
            .par_chunks_mut(CHUNK)
            .zip(self.v4.par_chunks(CHUNK))
            .zip(self.v_pred.par_chunks_mut(CHUNK))
            .zip(self.x_prev.par_chunks_mut(CHUNK))
            .for_each(|(((xw, v), vp), x_prev)| crate::kernels::integrate(xw, v, vp, x_prev, k));
        self.lambda_s.clear();
        self.lambda_s.resize(self.blocks.spring_blocks(), F8::ZERO);
        self.lambda_b.clear();
        self.lambda_b.resize(self.blocks.bend_blocks(), F8::ZERO);
        let iterations = p.iterations.max(1);
        for it in 0..iterations {
            self.project(dt, attach, &p, it + 1 == iterations);
        }
    }

    /// One constraint projection: every worker projects its share of the spring and bend
    /// blocks into its own accumulator (accumulating their multipliers); the body contacts and
    /// attachments add theirs; then every particle moves by the sum. `last`: the substep's
    /// last projection, which also sets the velocities.
    fn project(&mut self, dt: f32, attach: bool, p: &SimParams, last: bool) {
        self.project_blocks(dt, p);
        self.add_contact_corrections(dt, attach, p);
        let legacy = self.tangled_start();
        let legacy_moves = if legacy {
            let moves = self.self_contact_moves();
            for (&i, contact) in self.self_contacts.owners.iter().zip(&moves) {
                add_to(&mut self.acc[0][i as usize], *contact);
            }
            moves
        } else {
            Vec::new()
        };
        self.apply_corrections(dt, p.max_velocity_cm_s, last);
        // self contacts, on the positions the other corrections reached: the springs' pull,
        // large while seams close, would otherwise outweigh them under the speed limit (a
        // garment that started tangled had them with the other corrections, above)
        if !legacy {
            let moves = self.self_contact_moves();
            for (&i, contact) in self.self_contacts.owners.iter().zip(&moves) {
                add_to(&mut self.xw[i as usize], *contact);
                if last {
                    let v = &mut self.v4[i as usize];
                    let moved = add(xyz(*v), scale(*contact, 1.0 / dt));
                    let u = crate::selfcontact::inelastic(moved, *contact, dt);
                    *v = [u[0], u[1], u[2], 0.0];
                }
            }
        } else if last {
            for (&i, contact) in self.self_contacts.owners.iter().zip(&legacy_moves) {
                let v = &mut self.v4[i as usize];
                let u = crate::selfcontact::inelastic(xyz(*v), *contact, dt);
                *v = [u[0], u[1], u[2], 0.0];
            }
        }
        self.lift_out_of_body(dt, p, last);
    }

    /// The springs and bends: every worker projects its contiguous share of the blocks into its
    /// own accumulator, with its share of the multipliers.
    fn project_blocks(&mut self, dt: f32, p: &SimParams) {
        let n = self.xw.len();
        let (nsb, nbb) = (self.blocks.spring_blocks(), self.blocks.bend_blocks());
        let workers = rayon::current_num_threads().clamp(1, nsb.max(nbb).max(1));
        self.acc.resize_with(workers, Vec::new);
        let bend_on = p.bend_ke > 0.0 && p.bend_kd >= 0.0 && nbb > 0;
        let k = Coefficients {
            dt,
            alpha_s: 1.0 / (p.spring_ke * dt * dt),
            gamma_s: p.spring_kd / (p.spring_ke * dt),
            alpha_b: if bend_on {
                1.0 / (p.bend_ke * dt * dt)
            } else {
                0.0
            },
            gamma_b: if bend_on {
                p.bend_kd / (p.bend_ke * dt)
            } else {
                0.0
            },
        };
        let state = Predicted {
            xw: &self.xw,
            v: &self.v_pred,
        };
        // contiguous shares, each with its multipliers
        let mut shares = Vec::with_capacity(workers);
        let (mut ls, mut lb) = (&mut self.lambda_s[..], &mut self.lambda_b[..]);
        for (t, acc) in self.acc.iter_mut().enumerate() {
            let sr = nsb * t / workers..nsb * (t + 1) / workers;
            let br = if bend_on {
                nbb * t / workers..nbb * (t + 1) / workers
            } else {
                0..0
            };
            let (a, rest) = std::mem::take(&mut ls).split_at_mut(sr.len());
            ls = rest;
            let (b, rest) = std::mem::take(&mut lb).split_at_mut(br.len());
            lb = rest;
            shares.push((sr, br, a, b, acc));
        }
        let blocks = &self.blocks;
        shares.into_par_iter().for_each(|(sr, br, a, b, acc)| {
            acc.clear();
            acc.resize(n, [0.0; 4]);
            crate::kernels::project(blocks, sr, br, state, k, a, b, acc);
        });
    }

    /// Body contacts (with friction), attachments (when they hold) and the drags of tangled
    /// particles towards their own body part, from the same predicted positions, into the first
    /// accumulator.
    fn add_contact_corrections(&mut self, dt: f32, attach: bool, p: &SimParams) {
        let (xw, vp, w) = (&self.xw, &self.v_pred, &self.w);
        let acc0 = &mut self.acc[0];
        let (mu, r, relax) = (p.friction, p.particle_radius, p.contact_relax);
        for &(i, b, n) in &self.contact_list {
            let i = i as usize;
            let (xi, vpi) = (xyz(xw[i]), xyz(vp[i]));
            let c = dot(n, sub(xi, b)) - r;
            if c < 0.0 {
                let vt = sub(vpi, scale(n, dot(n, vpi)));
                let lt = norm(vt);
                let lf = (mu * c).max(-lt * dt);
                let df = if lt > 0.0 {
                    scale(vt, lf / lt)
                } else {
                    [0.0; 3]
                };
                add_to(&mut acc0[i], scale(sub(df, scale(n, c)), relax));
            }
        }
        if attach {
            for &(i, a) in &self.attach_list {
                let (i, a) = (i as usize, &self.attachments[a as usize]);
                let (xi, vpi) = (xyz(xw[i]), xyz(vp[i]));
                let c = dot(sub(xi, a.point), a.normal);
                if c < 0.0 && a.ke > 0.0 {
                    let alpha = 1.0 / (a.ke * dt * dt);
                    let gamma = a.kd / (a.ke * dt);
                    let den = (1.0 + gamma) * w[i] * dot(a.normal, a.normal) + alpha;
                    let dl = -(c + gamma * dt * dot(a.normal, vpi)) / den;
                    add_to(&mut acc0[i], scale(a.normal, w[i] * dl));
                }
            }
        }
        // drags: each tangled particle's pull towards its own body part (with the springs,
        // under the speed limit)
        let sc = &self.self_contacts;
        if sc.dragged > 0 {
            for &i in &sc.owners {
                let r = &sc.records
                    [sc.offsets[i as usize] as usize..sc.offsets[i as usize + 1] as usize];
                for d in r.iter().filter(|r| r.kind == KIND_DRAG) {
                    add_to(&mut acc0[i as usize], sub(d.f, xyz(xw[i as usize])));
                }
            }
        }
    }

    /// Every particle moves by the sum of its corrections, under the speed limit `max_v`
    /// (cm/s); on the `last` projection of the substep the velocities are set too.
    fn apply_corrections(&mut self, dt: f32, max_v: f32, last: bool) {
        let accs: Vec<&[P4]> = self.acc.iter().map(|a| &a[..]).collect();
        let moves = self.xw.par_chunks_mut(CHUNK).enumerate();
        if last {
            moves
                .zip(self.x_prev.par_chunks(CHUNK))
                .zip(self.v_pred.par_chunks(CHUNK))
                .zip(self.v4.par_chunks_mut(CHUNK))
                .for_each(|((((c, xw), x_prev), v_pred), v)| {
                    let part: Vec<&[P4]> =
                        accs.iter().map(|a| &a[c * CHUNK..][..xw.len()]).collect();
                    crate::kernels::apply(xw, &part, Some((x_prev, v_pred, v)), dt, max_v);
                });
        } else {
            moves.for_each(|(c, xw)| {
                let part: Vec<&[P4]> = accs.iter().map(|a| &a[c * CHUNK..][..xw.len()]).collect();
                crate::kernels::apply(xw, &part, None, dt, max_v);
            });
        }
    }

    /// A particle that the summed corrections left closer to the body surface itself than its
    /// radius (a stretched spring pulling it into the body outweighs the relaxed push; or it
    /// started inside) is projected out to that radius; particles resting in the thickness
    /// band, as everywhere in GarmentCodeData, are left alone.
    fn lift_out_of_body(&mut self, dt: f32, p: &SimParams, last: bool) {
        let floor = p.particle_radius - p.body_thickness;
        for &(i, b, n) in &self.contact_list {
            let i = i as usize;
            let c = dot(n, sub(xyz(self.xw[i]), b)) - floor;
            if c < 0.0 {
                add_to(&mut self.xw[i], scale(n, -c));
                if last {
                    // the push's velocity (added, as in `kernels::apply`, not the motion
                    // since the substep's start over dt)
                    add_to(&mut self.v4[i], scale(n, -c / dt));
                }
            }
        }
    }

    /// Whether the attachments hold in the coming frame: the garment has some, they were not
    /// released early, and their frame limit has not passed.
    pub fn attachments_hold(&self) -> bool {
        !self.attachments.is_empty()
            && self.released_at.is_none()
            && self.frame < self.params.attachment_frames
    }

    /// Moves the rest window on by the frame just run (`rest_window_frames`): opens one at the
    /// first frame the garment is free (released, or without attachments), and at its end says
    /// which fraction of the vertices moved more than `rest_cm` over it and opens the next.
    pub(crate) fn observe_rest_window(&mut self) -> Option<f32> {
        let window = self.params.rest_window_frames;
        if window == 0 || self.attachments_hold() {
            self.rest_window = None;
            return None;
        }
        let Some((from, start)) = &mut self.rest_window else {
            self.rest_window = Some((self.frame, self.x.clone()));
            return None;
        };
        if self.frame < *from + window {
            return None;
        }
        let moved = moved_fraction(&self.x, start, self.params.rest_cm);
        *from = self.frame;
        start.copy_from_slice(&self.x);
        Some(moved)
    }

    /// Sets every particle's velocity to zero, so that the next frame starts from rest.
    /// Stopping the motion whenever the kinetic energy has just peaked (kinetic damping, as in
    /// dynamic relaxation) takes a drape to the static state of its settings without changing
    /// that state: how `bench accuracy` finds each setting's equilibrium.
    pub fn halt(&mut self) {
        self.v.iter_mut().for_each(|v| *v = [0.0; 3]);
    }

    /// Releases the attachments from the coming frame on.
    pub fn release_attachments(&mut self) {
        if self.attachments_hold() {
            self.released_at = Some(self.frame);
        }
    }

    /// Runs frames until static (after the attachments are released and gravity is on) or the
    /// frame limit, or until `stop` says so.
    pub fn run(&mut self, stop: impl FnMut(&FrameStats) -> bool) -> (Outcome, Vec<FrameStats>) {
        let (params, attached) = (self.params.clone(), !self.attachments.is_empty());
        drive(&params, attached, self.frame, stop, |release| {
            if release {
                self.release_attachments();
            }
            let st = self.step_frame();
            let finite = self.x.iter().all(|p| p.iter().all(|c| c.is_finite()));
            (st, finite, self.attachments_hold(), self.released_at)
        })
    }

    /// Each self-contact owner's contact correction at the current positions: every contact's
    /// geometry once, its corrections added to the particles it moves, then averaged per
    /// particle (the GPU gathers the same per particle from the records).
    fn self_contact_moves(&mut self) -> Vec<V3> {
        let sc = &self.self_contacts;
        let (xw, w, h) = (&self.xw, &self.w, self.params.self_thickness);
        if !self.params.scatter_self_contacts {
            return sc
                .owners
                .par_iter()
                .with_min_len(256)
                .map(|&i| {
                    let r = &sc.records
                        [sc.offsets[i as usize] as usize..sc.offsets[i as usize + 1] as usize];
                    crate::selfcontact::particle_correction(
                        r,
                        |k| xyz(xw[k as usize]),
                        |k| w[k as usize],
                        h,
                    )
                })
                .collect();
        }
        self.contact_acc.resize(xw.len(), ([0.0; 3], 0.0));
        crate::selfcontact::scatter_corrections(
            &sc.contacts,
            |k| xyz(xw[k as usize]),
            |k| w[k as usize],
            h,
            &mut self.contact_acc,
        );
        let acc = &self.contact_acc;
        sc.owners
            .iter()
            .map(|&i| crate::selfcontact::averaged(acc[i as usize]))
            .collect()
    }

    /// Whether the garment started with more crossing edges than
    /// `SimParams::tangled_start_edges` (then it drapes with GarmentCodeData's self contacts).
    pub fn tangled_start(&self) -> bool {
        self.self_start_crossings
            .is_some_and(|n| n > self.params.tangled_start_edges)
    }

    /// Garment edges through the garment at the first self-contact search (the box mesh's
    /// own tangles); `None` before it or without self-collision.
    pub fn start_self_crossings(&self) -> Option<usize> {
        self.self_start_crossings
    }

    fn neighbours(&self, i: usize) -> &[u32] {
        &self.neighbour_list
            [self.neighbour_offsets[i] as usize..self.neighbour_offsets[i + 1] as usize]
    }

    /// The self contacts in force this frame (as last searched).
    pub fn self_contacts(&self) -> &SelfContacts {
        &self.self_contacts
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

    /// GarmentCodeData's intersection counts of the current drape: garment edges that cross the
    /// body surface, and garment edges that cross a garment triangle not their own.
    pub fn intersection_counts(&self) -> (usize, usize) {
        let body = self
            .springs
            .par_iter()
            .filter(|&&(i, j, _)| {
                self.body
                    .segment_crossings(self.x[i as usize], self.x[j as usize], [u32::MAX; 2])
                    > 0
            })
            .count();
        let cloth = BodyBvh::new(self.x.clone(), self.faces.clone(), |_| true);
        let own = self
            .springs
            .par_iter()
            .filter(|&&(i, j, _)| {
                cloth.segment_crossings(self.x[i as usize], self.x[j as usize], [i, j]) > 0
            })
            .count();
        (body, own)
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

    /// Whether every position and velocity is finite.
    pub fn all_finite(&self) -> bool {
        self.x
            .iter()
            .chain(&self.v)
            .all(|p| p.iter().all(|c| c.is_finite()))
    }
}

/// A garment edge across a sharp body feature is lifted off it only when both its ends are at
/// most this far behind the plane of the feature's point nearest the edge (cm).
const EDGE_LIFT: f32 = 0.5;

/// Particles per parallel task of the per-particle kernels (a multiple of eight).
const CHUNK: usize = 1024;

fn xyz(p: P4) -> V3 {
    [p[0], p[1], p[2]]
}

fn add_to(p: &mut P4, d: V3) {
    for k in 0..3 {
        p[k] += d[k];
    }
}

/// The frame loop of both backends. `step(release)` releases the attachments first when asked,
/// runs one frame and says whether every position is still finite, whether the attachments
/// still hold, and the frame they were released at early (None: not early). The drape ends
/// static, at rest over a window (`rest_window_frames`), at the frame limit, on a non-finite position or when
/// `stop` says so.
///
/// Static counts from 5 frames after gravity comes on or, for a garment with attachments, from
/// 5 frames after their release: at `attachment_frames` (GarmentCodeData), or with
/// `release_when_static` as soon as the garment is static under them.
pub(crate) fn drive(
    params: &SimParams,
    has_attachments: bool,
    start_frame: u32,
    mut stop: impl FnMut(&FrameStats) -> bool,
    mut step: impl FnMut(bool) -> (FrameStats, bool, bool, Option<u32>),
) -> (Outcome, Vec<FrameStats>) {
    let free_after = params.zero_gravity_frames + 5;
    let mut history = Vec::new();
    let mut frame = start_frame;
    let mut release = false;
    while frame < params.max_frames {
        let t = std::time::Instant::now();
        let (mut st, finite, holding, released_at) = step(std::mem::take(&mut release));
        st.frame_s = t.elapsed().as_secs_f32();
        frame = st.frame;
        history.push(st);
        if !finite {
            break;
        }
        let still = st.moving_fraction < params.static_fraction;
        if holding {
            // static under the attachments: release them for the next frame
            release = params.release_when_static && frame >= free_after && still;
        } else {
            let from = if has_attachments {
                released_at.unwrap_or(params.attachment_frames) + 5
            } else {
                free_after
            };
            if frame >= from.max(free_after) {
                if still {
                    return (Outcome::Static, history);
                }
                if st
                    .window_moving_fraction
                    .is_some_and(|f| f < params.static_fraction)
                {
                    return (Outcome::Settled, history);
                }
            }
        }
        if stop(&st) {
            break;
        }
    }
    (Outcome::NotStatic, history)
}

/// The fraction of the vertices that moved more than `threshold` (largest coordinate change)
/// from `start`.
fn moved_fraction(x: &[V3], start: &[V3], threshold: f32) -> f32 {
    let moved = x
        .par_iter()
        .zip(start)
        .filter(|(a, b)| {
            let d = sub(**a, **b);
            d[0].abs().max(d[1].abs()).max(d[2].abs()) > threshold
        })
        .count();
    moved as f32 / x.len().max(1) as f32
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
    FrameStats {
        frame,
        moving_fraction: moved_fraction(x, start, threshold),
        contacts: contacts.iter().flatten().count(),
        ..FrameStats::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ball (an octahedron subdivided four times onto a sphere of radius 10 cm) under a
    /// 40 x 40 cloth grid that falls onto it.
    fn ball_and_cloth() -> (BodyBvh, ClothScene) {
        let (p, f) = crate::bvh::sphere_mesh(10.0, 4);
        let body = BodyBvh::new(p, f, |_| true);
        let (positions, faces) = crate::bvh::grid_mesh(40, 0.75, [-15.0, 11.0, -15.0]);
        (body, ClothScene::from_mesh(positions, faces))
    }

    /// A cloth started through the top of the ball (up to 1 cm deep) is outside it, at least the
    /// particle radius off its surface, after one frame, and stays out as it falls over it.
    #[test]
    fn cloth_started_inside_the_body_ends_outside() {
        let (body, mut scene) = ball_and_cloth();
        for p in &mut scene.positions {
            p[1] = 9.0;
        }
        let inside = |x: &[V3]| {
            x.iter()
                .filter(|p| body.closest(**p, 50.0).is_some_and(|c| c.distance < 0.0))
                .count()
        };
        assert!(inside(&scene.positions) > 80);
        let params = SimParams {
            zero_gravity_frames: 0,
            ..SimParams::default()
        };
        let mut solver = Solver::new(&scene, &body, None, params.clone());
        for frame in 0..60 {
            solver.step_frame();
            let (clear, n) = solver.body_clearance();
            assert_eq!(n, 0, "frame {frame}: {n} inside");
            assert!(
                clear >= params.particle_radius * 0.99,
                "frame {frame}: {clear}"
            );
        }
        assert!(solver.all_finite());
    }

    /// The counts see a cloth pushed through the ball and one folded through itself, and
    /// nothing on a flat cloth beside it.
    #[test]
    fn intersections_are_counted() {
        let (body, scene) = ball_and_cloth();
        let solver = Solver::new(&scene, &body, None, SimParams::default());
        assert_eq!(solver.intersection_counts(), (0, 0));
        let mut through = scene.clone();
        for p in &mut through.positions {
            p[1] = 0.3; // the grid's plane cuts the ball near its centre
        }
        let s = Solver::new(&through, &body, None, SimParams::default());
        let (b, own) = s.intersection_counts();
        assert!(b > 50 && own == 0, "{b} {own}");
        // the right half folded over onto the left one, tilted so that it passes through it
        let mut folded = scene.clone();
        for p in folded.positions.iter_mut().filter(|p| p[0] > 0.1) {
            let x = p[0];
            p[0] = -x + 0.31;
            p[1] = 11.0 + (x - 7.0) * 0.2;
        }
        let s = Solver::new(&folded, &body, None, SimParams::default());
        assert!(
            s.intersection_counts().1 > 10,
            "{:?}",
            s.intersection_counts()
        );
    }

    /// With `release_when_static`, a cloth held by an attachment is released as soon as it is
    /// static under it, well before `attachment_frames`, and the drape ends static at least 5
    /// frames later; with GarmentCodeData's schedule the same drape holds on to frame 400 and
    /// cannot end before 405.
    #[test]
    fn attachments_are_released_once_the_garment_is_static_under_them() {
        let (body, mut scene) = ball_and_cloth();
        // the middle row is held above y = 5 cm: always satisfied on top of the ball, so the
        // hold changes nothing but the schedule
        let row: Vec<u32> = (0..40).map(|k| 20 * 40 + k).collect();
        scene.attachments.push(Attachment {
            label: "lower_interface".into(),
            vertices: row,
            point: [0.0, 5.0, 0.0],
            normal: [0.0, 1.0, 0.0],
            ke: 1000.0,
            kd: 10.0,
        });
        let run = |early: bool| {
            let params = SimParams {
                release_when_static: early,
                self_collision: false,
                ..SimParams::default()
            };
            let mut solver = Solver::new(&scene, &body, None, params);
            let (outcome, history) = solver.run(|_| false);
            (outcome, history.len() as u32, solver.released_at)
        };
        let (outcome, frames, released) = run(true);
        let at = released.expect("released early");
        assert_eq!(outcome, Outcome::Static);
        assert!((15..300).contains(&at), "released at {at}");
        assert!(
            frames >= at + 5 && frames < 400,
            "static after {frames} frames"
        );
        let (outcome, frames, released) = run(false);
        assert_eq!(outcome, Outcome::Static);
        assert_eq!(released, None);
        assert!(frames >= 405, "{frames}");
    }

    /// The contact search skips particles that cannot be in reach; the contacts it finds are
    /// exactly those of a search of every particle, frame after frame, while the cloth falls
    /// onto the ball and settles.
    #[test]
    fn skipping_far_particles_loses_no_contact() {
        let (body, scene) = ball_and_cloth();
        let params = SimParams {
            zero_gravity_frames: 0,
            gravity: -981.0,
            max_velocity_cm_s: 200.0,
            ..SimParams::default()
        };
        let mut solver = Solver::new(&scene, &body, None, params.clone());
        let reach = params.body_thickness + params.contact_margin + params.particle_radius + 2.0;
        let band = params.contact_margin + params.particle_radius;
        let (mut skipped, mut found) = (0, 0);
        for _ in 0..120 {
            let (searched, _) = solver.collide();
            skipped += solver.x.len() - searched;
            for (i, &x) in solver.x.iter().enumerate() {
                let want = body.closest(x, reach).and_then(|c| {
                    let d = c.distance - params.body_thickness;
                    (d < band).then(|| (sub(x, scale(c.normal, d)), c.normal))
                });
                if solver.lifted.contains(&(i as u32)) {
                    continue;
                }
                match (want, solver.contacts[i]) {
                    (None, None) => {}
                    (Some((b, n)), Some((b2, n2))) => {
                        found += 1;
                        // the search starts from the particle's last face: the same
                        // answer up to ties between faces at the same distance (to float
                        // rounding), whose closest points differ by rounding
                        assert!(
                            norm(sub(b, b2)) < 5e-4 && norm(sub(n, n2)) < 5e-3,
                            "particle {i}: want {b:?} {n:?}, got {b2:?} {n2:?}"
                        );
                    }
                    (w, g) => panic!(
                        "frame {}, particle {i}: want {w:?}, got {g:?}",
                        solver.frame
                    ),
                }
            }
            solver.step_frame();
        }
        assert!(solver.all_finite());
        // the test means something: contacts were made, and searches were skipped
        assert!(
            found > 1000 && skipped > 10_000,
            "found {found}, skipped {skipped}"
        );
    }
}
