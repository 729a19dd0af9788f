//! The CPU backend's kernels, eight lanes at a time: the integration of a substep, the
//! constraint projection (stretch springs and dihedral bends, every one reading the same
//! predicted positions and adding its corrections into an accumulator: Jacobi, as the GPU
//! backend and GarmentCodeData's Warp), the application of the corrections and the velocities.
//! Each is compiled twice on x86-64, for the baseline (SSE2) and for AVX2, chosen at run time.
//! Particle arrays are padded to a multiple of eight (padding: zero position, velocity and
//! inverse mass; no constraint refers to it).

// lane loops index several arrays with one lane number, on purpose
#![allow(clippy::needless_range_loop)]

use std::ops::Range;

use crate::lanes::{Lanes, Portable, F8, LANES, P4, V8};

/// The constraints in lane blocks; the last block of each kind is padded with degenerate
/// constraints (all indices 0, rest length 0) that the kernels mask out.
#[derive(Clone, Debug, Default)]
pub(crate) struct Blocks {
    spring_i: Vec<[u32; LANES]>,
    spring_j: Vec<[u32; LANES]>,
    spring_rest: Vec<F8>,
    /// (o0, o1, v0, v1) per lane: the two opposite vertices, then the shared edge.
    bend: Vec<[[u32; LANES]; 4]>,
    /// One more than the largest particle index of any constraint.
    particles: usize,
}

impl Blocks {
    /// Lane `l` of block `b` holds constraint `l * blocks + b`: eight streams through
    /// eight regions of the mesh, so that the lanes of a block rarely share a particle.
    pub fn new(springs: &[(u32, u32, f32)], bends: &[[u32; 4]]) -> Self {
        let mut b = Blocks::default();
        let ns = springs.len().div_ceil(LANES);
        for blk in 0..ns {
            let (mut i, mut j, mut rest) = ([0; LANES], [0; LANES], F8::ZERO);
            for l in 0..LANES {
                if let Some(s) = springs.get(l * ns + blk) {
                    (i[l], j[l], rest.0[l]) = *s;
                }
            }
            b.spring_i.push(i);
            b.spring_j.push(j);
            b.spring_rest.push(rest);
        }
        let nb = bends.len().div_ceil(LANES);
        for blk in 0..nb {
            let mut v = [[0; LANES]; 4];
            for l in 0..LANES {
                if let Some(e) = bends.get(l * nb + blk) {
                    for k in 0..4 {
                        v[k][l] = e[k];
                    }
                }
            }
            b.bend.push(v);
        }
        let top = springs
            .iter()
            .map(|s| s.0.max(s.1))
            .chain(bends.iter().flatten().copied());
        b.particles = top.max().map_or(0, |m| m as usize + 1);
        b
    }
    pub fn spring_blocks(&self) -> usize {
        self.spring_i.len()
    }
    pub fn bend_blocks(&self) -> usize {
        self.bend.len()
    }
}

/// XPBD coefficients of a substep: compliance `alpha = 1 / (ke dt²)` and damping
/// `gamma = kd / (ke dt)` of springs and bends.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Coefficients {
    pub dt: f32,
    pub alpha_s: f32,
    pub gamma_s: f32,
    pub alpha_b: f32,
    pub gamma_b: f32,
}

/// The state the constraints read: predicted positions with inverse masses, and velocities.
#[derive(Clone, Copy)]
pub(crate) struct Predicted<'a> {
    pub xw: &'a [P4],
    pub v: &'a [P4],
}

/// While alive, the thread treats subnormal floats as zero (x86-64's FTZ and DAZ flags; as
/// GPUs do): cloth corrections fade through the subnormal range as a drape settles, and every
/// operation on a subnormal costs a hundred cycles or more. Restores the flags when dropped.
struct FlushDenormals {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

impl FlushDenormals {
    #[allow(deprecated)] // _mm_getcsr / _mm_setcsr: no other stable way to set the flags
    fn new() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_mm_getcsr, _mm_setcsr};
            const FTZ: u32 = 1 << 15;
            const DAZ: u32 = 1 << 6;
            // SAFETY: reads and sets this thread's SSE control flags, nothing else
            let saved = unsafe { _mm_getcsr() };
            // SAFETY: as above: this thread's flags only, restored on drop
            unsafe { _mm_setcsr(saved | FTZ | DAZ) };
            Self { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        Self {}
    }
}

impl Drop for FlushDenormals {
    #[allow(deprecated)]
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: restores the flags read in `new`
        unsafe {
            std::arch::x86_64::_mm_setcsr(self.saved)
        };
    }
}

/// Defines `pub(crate) fn $name(args)` that runs `$generic::<Avx2>` where the CPU has AVX2
/// (compiled for it) and `$generic::<Portable>` elsewhere.
macro_rules! lanes_kernel {
    ($(#[$m:meta])* fn $name:ident => $generic:ident($($arg:ident: $ty:ty),* $(,)?)) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        pub(crate) fn $name($($arg: $ty),*) {
            let _flush = FlushDenormals::new();
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                #[target_feature(enable = "avx2")]
                #[allow(clippy::too_many_arguments)]
                fn avx2($($arg: $ty),*) {
                    $generic::<crate::lanes::Avx2>($($arg),*)
                }
                // SAFETY: the CPU has AVX2, checked just above
                return unsafe { avx2($($arg),*) };
            }
            $generic::<Portable>($($arg),*)
        }
    };
}

lanes_kernel!(
    /// Projects spring blocks `springs` and bend blocks `bends`, accumulating their multipliers
    /// in `lambda_s` / `lambda_b` (one entry per block of the ranges) and adding every position
    /// correction to `acc`.
    fn project => project_lanes(
        blocks: &Blocks,
        springs: Range<usize>,
        bends: Range<usize>,
        state: Predicted,
        k: Coefficients,
        lambda_s: &mut [F8],
        lambda_b: &mut [F8],
        acc: &mut [P4],
    )
);

/// Integration settings of a substep (cm, s).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Integration {
    pub dt: f32,
    pub gravity: f32,
    pub damping: f32,
    pub damping_velocity: f32,
    /// Every velocity's factor for the linear damping (1: none).
    pub linear_factor: f32,
    pub max_velocity_cm_s: f32,
}

lanes_kernel!(
    /// The substep's prediction for the particles of `xw` (positions and inverse masses; a
    /// multiple of eight): remembers them in `x_prev`, adds gravity to the velocities `v` of
    /// particles with mass, damps them globally (`v *= exp(-damping |v| dt)` above the damping
    /// velocity) and limits their speed, keeps them in `vp` and moves the particles.
    fn integrate => integrate_lanes(
        xw: &mut [P4],
        v: &[P4],
        vp: &mut [P4],
        x_prev: &mut [P4],
        k: Integration,
    )
);

#[inline(always)]
fn integrate_lanes<L: Lanes>(
    xw: &mut [P4],
    v: &[P4],
    vp: &mut [P4],
    x_prev: &mut [P4],
    k: Integration,
) {
    let blocks = xw
        .chunks_exact_mut(LANES)
        .zip(v.chunks_exact(LANES))
        .zip(vp.chunks_exact_mut(LANES))
        .zip(x_prev.chunks_exact_mut(LANES));
    let one = L::splat(1.0);
    for (((xw, v), vp), x_prev) in blocks {
        let [x, y, z, w] = L::load4(xw);
        L::store4(x_prev, [x, y, z, w]);
        let [vx, vy, vz, _] = L::load4(v);
        let vy = vy + L::splat(k.gravity * k.dt).and(w.gt(0.0));
        let mut vel = V8([vx, vy, vz]);
        let s = vel.norm();
        if k.damping > 0.0 {
            let f = (s * (-k.damping * k.dt)).exp();
            vel = vel.scale(L::select(s.gt(k.damping_velocity), f, one));
        }
        if k.linear_factor != 1.0 {
            vel = vel.scale(L::splat(k.linear_factor));
        }
        if k.max_velocity_cm_s > 0.0 {
            let fast = s.gt(k.max_velocity_cm_s);
            vel = vel.scale(L::select(fast, L::splat(k.max_velocity_cm_s) / s, one));
        }
        let [vx, vy, vz] = vel.0;
        L::store4(vp, [vx, vy, vz, L::splat(0.0)]);
        let [x, y, z] = V8([x, y, z]).add(vel.scale(L::splat(k.dt))).0;
        L::store4(xw, [x, y, z, w]);
    }
}

lanes_kernel!(
    /// Adds the corrections of every accumulator in `accs` (each as long as `xw`) to the
    /// positions of `xw`; with `finish` (`x_prev`, `v_pred`, `v`), then also sets the
    /// velocities `v` and limits their speed (moving particles back accordingly). The velocity
    /// is the predicted one plus the substep's corrections over dt, not the motion since
    /// `x_prev` over dt: in f32, a position 100 cm from the origin cannot move by less than
    /// about 4e-6 cm, so at small time steps the motion since `x_prev` loses the gravity of a
    /// substep (about 7e-6 cm at 20 substeps per frame, 1.7e-6 cm at 40: nothing falls).
    fn apply => apply_lanes(
        xw: &mut [P4],
        accs: &[&[P4]],
        finish: Option<(&[P4], &[P4], &mut [P4])>,
        dt: f32,
        max_velocity_cm_s: f32,
    )
);

#[inline(always)]
fn apply_lanes<L: Lanes>(
    xw: &mut [P4],
    accs: &[&[P4]],
    finish: Option<(&[P4], &[P4], &mut [P4])>,
    dt: f32,
    max_velocity_cm_s: f32,
) {
    assert!(accs.iter().all(|a| a.len() == xw.len()));
    let one = L::splat(1.0);
    let (x_prev, v_pred, mut v) = match finish {
        Some((p, vp, v)) => {
            assert!(p.len() == xw.len() && vp.len() == xw.len() && v.len() == xw.len());
            (Some(p), Some(vp), Some(v))
        }
        None => (None, None, None),
    };
    for (b, xw) in xw.chunks_exact_mut(LANES).enumerate() {
        let r = b * LANES..(b + 1) * LANES;
        let [mut x, mut y, mut z, w] = L::load4(xw);
        for a in accs {
            let [dx, dy, dz, _] = L::load4(&a[r.clone()]);
            (x, y, z) = (x + dx, y + dy, z + dz);
        }
        if let (Some(x_prev), Some(v_pred), Some(v)) = (x_prev, v_pred, v.as_deref_mut()) {
            let [px, py, pz, _] = L::load4(&x_prev[r.clone()]);
            let prev = V8([px, py, pz]);
            let [ux, uy, uz, _] = L::load4(&v_pred[r.clone()]);
            let predicted_v = V8([ux, uy, uz]);
            // the position the integration predicted, as it computed it
            let predicted_x = prev.add(predicted_v.scale(L::splat(dt)));
            let corrections = V8([x, y, z]).sub(predicted_x);
            let mut vel = predicted_v.add(corrections.scale(L::splat(1.0 / dt)));
            if max_velocity_cm_s > 0.0 {
                let s = vel.norm();
                let fast = s.gt(max_velocity_cm_s);
                vel = vel.scale(L::select(fast, L::splat(max_velocity_cm_s) / s, one));
                let back = prev.add(vel.scale(L::splat(dt)));
                x = L::select(fast, back.0[0], x);
                y = L::select(fast, back.0[1], y);
                z = L::select(fast, back.0[2], z);
            }
            let [vx, vy, vz] = vel.0;
            L::store4(&mut v[r], [vx, vy, vz, L::splat(0.0)]);
        }
        L::store4(xw, [x, y, z, w]);
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn project_lanes<L: Lanes>(
    blocks: &Blocks,
    springs: Range<usize>,
    bends: Range<usize>,
    s: Predicted,
    k: Coefficients,
    lambda_s: &mut [F8],
    lambda_b: &mut [F8],
    acc: &mut [P4],
) {
    // SAFETY of the gathers and scatters below: every index of every block is below
    // `particles` (and the padding is 0), so once this holds they need no bounds checks
    let n = blocks.particles;
    assert!(s.xw.len() >= n && s.v.len() >= n && acc.len() >= n);
    assert!(springs.end <= blocks.spring_blocks() && bends.end <= blocks.bend_blocks());
    let dt = k.dt;
    for (b, lambda) in springs.zip(lambda_s.iter_mut()) {
        let (bi, bj) = (&blocks.spring_i[b], &blocks.spring_j[b]);
        // SAFETY: the blocks' indices are below `particles`, which the slices hold (above)
        let ((xi, wi), (xj, wj)) =
            unsafe { (V8::<L>::gather(s.xw, bi), V8::<L>::gather(s.xw, bj)) };
        let d = xi.sub(xj);
        // SAFETY: the blocks' indices are below `particles`, which the slices hold (above)
        let dv = unsafe { V8::<L>::gather(s.v, bi).0.sub(V8::<L>::gather(s.v, bj).0) };
        let l = d.norm();
        let live = l.gt(0.0);
        let n = d.scale(l.recip_where(live));
        let c = l - L::load(&blocks.spring_rest[b]);
        let damp = n.dot(dv) * (k.gamma_s * dt);
        let den = (wi + wj) * (1.0 + k.gamma_s) + k.alpha_s;
        let lam = L::load(lambda);
        let dl = (-(c + lam * k.alpha_s + damp) / den).and(live);
        (lam + dl).store(lambda);
        // SAFETY: the blocks' indices are below `particles`, which the slices hold (above)
        unsafe {
            n.scale(wi * dl).scatter_add(acc, bi);
            n.scale(-(wj * dl)).scatter_add(acc, bj);
        }
    }
    for (b, lambda) in bends.zip(lambda_b.iter_mut()) {
        let idx = &blocks.bend[b];
        // (loops, not closures: a closure would not inherit the kernel's target features)
        let (mut xs, mut ww) = ([V8([L::splat(0.0); 3]); 4], [L::splat(0.0); 4]);
        for q in 0..4 {
            // SAFETY: the blocks' indices are below `particles`, which the slices hold (above)
            (xs[q], ww[q]) = unsafe { V8::<L>::gather(s.xw, &idx[q]) };
        }
        let [x1, x2, x3, x4] = xs;
        let n1 = x3.sub(x1).cross(x4.sub(x1));
        let n2 = x4.sub(x2).cross(x3.sub(x2));
        let e = x4.sub(x3);
        let (l1, l2, le) = (n1.norm(), n2.norm(), e.norm());
        let live = l1.ge(1e-6).and(l2.ge(1e-6)).and(le.ge(1e-6));
        let n1 = n1.scale(l1.recip_where(live));
        let n2 = n2.scale(l2.recip_where(live));
        let eh = e.scale(le.recip_where(live));
        let theta = n1.dot(n2).acos();
        let sign = -n1.cross(n2).dot(e).sign_one();
        let g = [
            n1.scale(sign * le),
            n2.scale(sign * le),
            n1.scale(x1.sub(x4).dot(eh))
                .add(n2.scale(x2.sub(x4).dot(eh)))
                .scale(sign),
            n1.scale(x3.sub(x1).dot(eh))
                .add(n2.scale(x3.sub(x2).dot(eh)))
                .scale(sign),
        ];
        let mut den = L::splat(0.0);
        let mut vdot = L::splat(0.0);
        for q in 0..4 {
            den = den + ww[q] * g[q].dot(g[q]);
            // SAFETY: the blocks' indices are below `particles`, which the slices hold (above)
            vdot = vdot + g[q].dot(unsafe { V8::<L>::gather(s.v, &idx[q]) }.0);
        }
        let den = den * (1.0 + k.gamma_b) + k.alpha_b;
        let live = live.and(den.gt(0.0));
        let lam = L::load(lambda);
        let dl = -(theta + lam * k.alpha_b + vdot * (k.gamma_b * dt)) * den.recip_where(live);
        (lam + dl).store(lambda);
        for q in 0..4 {
            // SAFETY: the blocks' indices are below `particles`, which the slices hold (above)
            unsafe { g[q].scale(ww[q] * dl).scatter_add(acc, &idx[q]) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A wrinkled 12 x 9 grid: springs along rows, columns and diagonals, a bend per
    /// interior diagonal; positions, velocities and masses that vary.
    /// Positions with inverse masses, velocities, springs, bends.
    type Grid = (Vec<P4>, Vec<P4>, Vec<(u32, u32, f32)>, Vec<[u32; 4]>);

    fn grid() -> Grid {
        let (nx, ny) = (12u32, 9u32);
        let id = |i: u32, j: u32| i + nx * j;
        let mut xw = Vec::new();
        let mut v = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let (x, y) = (i as f32 * 1.5, j as f32 * 1.5);
                let z = 0.3 * (0.7 * x).sin() * (0.4 * y).cos();
                xw.push([x, y, z, 0.5 + 0.01 * ((i * 7 + j * 3) % 11) as f32]);
                v.push([0.1 * (x * 0.3).cos(), -0.2, 0.05 * (y * 0.2).sin(), 0.0]);
            }
        }
        // padding to a multiple of eight, as the solver keeps it
        while xw.len() % LANES != 0 {
            xw.push([0.0; 4]);
            v.push([0.0; 4]);
        }
        let mut springs = Vec::new();
        let mut bends = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                if i + 1 < nx {
                    springs.push((id(i, j), id(i + 1, j), 1.45));
                }
                if j + 1 < ny {
                    springs.push((id(i, j), id(i, j + 1), 1.55));
                }
                if i + 1 < nx && j + 1 < ny {
                    springs.push((id(i, j), id(i + 1, j + 1), 2.1));
                    bends.push([id(i + 1, j), id(i, j + 1), id(i, j), id(i + 1, j + 1)]);
                }
            }
        }
        (xw, v, springs, bends)
    }

    fn run<L: Lanes>(
        blocks: &Blocks,
        xw: &[P4],
        v: &[P4],
        iterations: usize,
    ) -> (Vec<P4>, Vec<F8>) {
        let k = Coefficients {
            dt: 1.0 / 600.0,
            alpha_s: 1.0 / (5e4 / 600.0 / 600.0),
            gamma_s: 10.0 / (5e4 / 600.0),
            alpha_b: 1.0 / (100.0 / 600.0 / 600.0),
            gamma_b: 10.0 / (100.0 / 600.0),
        };
        let mut acc = vec![[0.0f32; 4]; xw.len()];
        let mut ls = vec![F8::ZERO; blocks.spring_blocks()];
        let mut lb = vec![F8::ZERO; blocks.bend_blocks()];
        for _ in 0..iterations {
            project_lanes::<L>(
                blocks,
                0..blocks.spring_blocks(),
                0..blocks.bend_blocks(),
                Predicted { xw, v },
                k,
                &mut ls,
                &mut lb,
                &mut acc,
            );
        }
        ls.extend(lb);
        (acc, ls)
    }

    /// The lane kernels against a scalar transcription of the same formulas.
    #[test]
    fn projection_matches_scalar_formulas() {
        let (xw, v, springs, bends) = grid();
        let blocks = Blocks::new(&springs, &bends);
        let (acc, _) = run::<Portable>(&blocks, &xw, &v, 1);
        let mut want = vec![[0.0f64; 3]; xw.len()];
        let dt = 1.0f64 / 600.0;
        let (alpha, gamma) = (1.0 / (5e4 * dt * dt), 10.0 / (5e4 * dt));
        let p = |i: u32| [0, 1, 2].map(|c| xw[i as usize][c] as f64);
        let vel = |i: u32| [0, 1, 2].map(|c| v[i as usize][c] as f64);
        let w = |i: u32| xw[i as usize][3] as f64;
        for &(i, j, rest) in &springs {
            let d = [0, 1, 2].map(|c| p(i)[c] - p(j)[c]);
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let n = d.map(|c| c / l);
            let dv: f64 = (0..3).map(|c| n[c] * (vel(i)[c] - vel(j)[c])).sum();
            let dl = -(l - rest as f64 + gamma * dt * dv) / ((1.0 + gamma) * (w(i) + w(j)) + alpha);
            for c in 0..3 {
                want[i as usize][c] += n[c] * w(i) * dl;
                want[j as usize][c] -= n[c] * w(j) * dl;
            }
        }
        // bends: only check that they add (the GPU test compares the whole solver); here the
        // springs alone must match, so compare against a springs-only projection
        let springs_only = Blocks::new(&springs, &[]);
        let (acc_s, _) = run::<Portable>(&springs_only, &xw, &v, 1);
        let mut worst = 0.0f64;
        for (a, b) in acc_s.iter().zip(&want) {
            for c in 0..3 {
                worst = worst.max((a[c] as f64 - b[c]).abs());
            }
        }
        assert!(
            worst < 1e-6,
            "springs differ from the scalar formulas by {worst}"
        );
        assert!(
            acc.iter().zip(&acc_s).any(|(a, b)| a != b),
            "bends add nothing"
        );
        assert!(acc.iter().flatten().all(|c| c.is_finite()));
    }

    /// The AVX2 build of the kernels gives the portable build's results bit for bit (same
    /// operations in the same order; no fused multiply-adds).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_and_portable_kernels_agree_bit_for_bit() {
        if !crate::lanes::tests::avx2_or_acknowledged_skip() {
            return;
        }
        let (xw, v, springs, bends) = grid();
        let blocks = Blocks::new(&springs, &bends);
        #[target_feature(enable = "avx2")]
        fn avx(blocks: &Blocks, xw: &[P4], v: &[P4]) -> (Vec<P4>, Vec<F8>) {
            run::<crate::lanes::Avx2>(blocks, xw, v, 3)
        }
        // SAFETY: the CPU has AVX2
        let fast = unsafe { avx(&blocks, &xw, &v) };
        let plain = run::<Portable>(&blocks, &xw, &v, 3);
        let bits = |r: &(Vec<P4>, Vec<F8>)| -> Vec<u32> {
            r.0.iter()
                .flatten()
                .chain(r.1.iter().flat_map(|f| f.0.iter()))
                .map(|c| c.to_bits())
                .collect()
        };
        assert_eq!(bits(&fast), bits(&plain));
        // and the integration and application kernels too
        let k = Integration {
            dt: 1.0 / 600.0,
            gravity: -9.81,
            damping: 0.25,
            damping_velocity: 0.0,
            linear_factor: 0.999,
            max_velocity_cm_s: 0.2,
        };
        let step = |avx2: bool| {
            let (mut x, mut vp, mut prev) = (
                xw.clone(),
                vec![[0.0; 4]; xw.len()],
                vec![[0.0; 4]; xw.len()],
            );
            let mut vel = v.clone();
            #[target_feature(enable = "avx2")]
            fn both_avx(
                x: &mut [P4],
                v: &mut [P4],
                vp: &mut [P4],
                prev: &mut [P4],
                acc: &[P4],
                k: Integration,
            ) {
                integrate_lanes::<crate::lanes::Avx2>(x, v, vp, prev, k);
                apply_lanes::<crate::lanes::Avx2>(
                    x,
                    &[acc],
                    Some((prev, vp, v)),
                    k.dt,
                    k.max_velocity_cm_s,
                );
            }
            fn both_plain(
                x: &mut [P4],
                v: &mut [P4],
                vp: &mut [P4],
                prev: &mut [P4],
                acc: &[P4],
                k: Integration,
            ) {
                integrate_lanes::<Portable>(x, v, vp, prev, k);
                apply_lanes::<Portable>(x, &[acc], Some((prev, vp, v)), k.dt, k.max_velocity_cm_s);
            }
            if avx2 {
                // SAFETY: the CPU has AVX2
                unsafe { both_avx(&mut x, &mut vel, &mut vp, &mut prev, &fast.0, k) };
            } else {
                both_plain(&mut x, &mut vel, &mut vp, &mut prev, &fast.0, k);
            }
            x.iter()
                .chain(&vel)
                .flatten()
                .map(|c| c.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(step(true), step(false));
    }
}
