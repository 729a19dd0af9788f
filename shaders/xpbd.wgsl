// XPBD cloth substep kernels (garmentgen-sim's GPU backend). The same algorithm as the CPU
// backend in crates/sim/src/solver.rs: integrate, then per iteration springs and bending write
// their corrections into per-constraint slots (the *_first kernels start the multipliers at
// zero, the *_more kernels go on from the previous iteration's) and every particle gathers its
// slots, its body contact and its attachments (`apply`; on the last iteration `gather`, which
// also sets the velocities and applies the speed limit). Units: cm, s.
//
// Buffers (f32 unless noted), n particles:
//   state:  x[3n] | v[3n] | vp[3n] (velocity predicted at the substep start) | xprev[3n] | w[n]
//   topo (u32): springs (i, j) pairs | bends (o0, o1, v0, v1)
//   rest:   spring rest lengths
//   deltas: 3 floats per slot (2 slots per spring, then 4 per bend)
//   lambda: XPBD multipliers, springs then bends (accumulated over a substep's iterations)
//   csr (u32): slot_start[n + 1] | slots | attach_start[n + 1]
//   aux:    contacts (bx, by, bz, nx, ny, nz, flag) per particle | attachments
//           (px, py, pz, nx, ny, nz, ke, kd)
//   selfc (u32): record_start[n + 1] | self-contact records of 8 words, sorted by the particle
//           they move: kind, own, a, b, c, then three f32 (as bits): kind 0 point-triangle
//           (own off triangle a b c, f.x its side), kind 1 edge-edge (edge own-a off edge b-c,
//           f the direction between them when found), kind 2 drag (own pulled to f).
//           Found once per frame on the CPU (crates/sim/src/selfcontact.rs), as the body contacts.
//   selfd:  per particle its self correction of the projection (contact xyz, drag xyz), written
//           by `self_contacts` (which reads other particles' positions, so it runs as a pass of
//           its own before `apply` / `gather` move them)

struct Params {
    n: u32,
    n_springs: u32,
    n_bends: u32,
    attach_on: u32,
    dt: f32,
    gravity: f32,
    damping: f32,
    damping_velocity: f32,
    max_velocity_cm_s: f32,
    spring_alpha: f32,
    spring_gamma: f32,
    bend_alpha: f32,
    bend_gamma: f32,
    bend_on: u32,
    friction: f32,
    radius: f32,
    relax: f32,
    slots_offset: u32,
    attach_start_offset: u32,
    attach_offset: u32,
    thickness: f32,
    self_thickness: f32,
    self_offset: u32,
    // 1: self contacts found before `apply` / `gather` and applied with the other corrections,
    // under the speed limit (garments that start tangled); 0: found and applied after them
    self_first: u32,
    // every velocity's factor for the linear damping (1: none)
    linear_factor: f32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
};

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read_write> state: array<f32>;
@group(0) @binding(2) var<storage, read> topo: array<u32>;
@group(0) @binding(3) var<storage, read> rest: array<f32>;
@group(0) @binding(4) var<storage, read_write> deltas: array<f32>;
@group(0) @binding(5) var<storage, read> csr: array<u32>;
@group(0) @binding(6) var<storage, read> aux: array<f32>;
@group(0) @binding(7) var<storage, read_write> lambda: array<f32>;
@group(0) @binding(8) var<storage, read> selfc: array<u32>;
@group(0) @binding(9) var<storage, read_write> selfd: array<f32>;

fn ld(base: u32, i: u32) -> vec3<f32> {
    let k = base + 3u * i;
    return vec3<f32>(state[k], state[k + 1u], state[k + 2u]);
}
fn st(base: u32, i: u32, p: vec3<f32>) {
    let k = base + 3u * i;
    state[k] = p.x;
    state[k + 1u] = p.y;
    state[k + 2u] = p.z;
}
fn put_delta(slot: u32, d: vec3<f32>) {
    deltas[3u * slot] = d.x;
    deltas[3u * slot + 1u] = d.y;
    deltas[3u * slot + 2u] = d.z;
}
fn X() -> u32 { return 0u; }
fn V() -> u32 { return 3u * P.n; }
fn VP() -> u32 { return 6u * P.n; }
fn XPREV() -> u32 { return 9u * P.n; }
fn W(i: u32) -> f32 { return state[12u * P.n + i]; }

@compute @workgroup_size(64)
fn integrate(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= P.n) { return; }
    let x = ld(X(), i);
    st(XPREV(), i, x);
    var vel = ld(V(), i);
    if (W(i) > 0.0) { vel.y = vel.y + P.gravity * P.dt; }
    let s = length(vel);
    if (P.damping > 0.0 && s > P.damping_velocity) { vel = vel * exp(-P.damping * s * P.dt); }
    if (P.linear_factor != 1.0) { vel = vel * P.linear_factor; }
    if (P.max_velocity_cm_s > 0.0 && s > P.max_velocity_cm_s) { vel = vel * (P.max_velocity_cm_s / s); }
    st(VP(), i, vel);
    st(X(), i, x + vel * P.dt);
}

@compute @workgroup_size(64)
fn springs_first(@builtin(global_invocation_id) gid: vec3<u32>) {
    spring(gid.x, true);
}

@compute @workgroup_size(64)
fn springs_more(@builtin(global_invocation_id) gid: vec3<u32>) {
    spring(gid.x, false);
}

fn spring(k: u32, first: bool) {
    if (k >= P.n_springs) { return; }
    if (first) { lambda[k] = 0.0; }
    let i = topo[2u * k];
    let j = topo[2u * k + 1u];
    put_delta(2u * k, vec3<f32>(0.0));
    put_delta(2u * k + 1u, vec3<f32>(0.0));
    let d = ld(X(), i) - ld(X(), j);
    let l = length(d);
    if (l <= 0.0) { return; }
    let n = d / l;
    let c = l - rest[k];
    let damp = P.spring_gamma * P.dt * dot(n, ld(VP(), i) - ld(VP(), j));
    let wi = W(i);
    let wj = W(j);
    let den = (1.0 + P.spring_gamma) * (wi + wj) + P.spring_alpha;
    let dl = -(c + P.spring_alpha * lambda[k] + damp) / den;
    lambda[k] = lambda[k] + dl;
    put_delta(2u * k, n * (wi * dl));
    put_delta(2u * k + 1u, n * (-wj * dl));
}

// arccos as the CPU backend computes it (Abramowitz and Stegun 4.4.46)
fn acos_as(x0: f32) -> f32 {
    let x = clamp(x0, -1.0, 1.0);
    let a = abs(x);
    let p = 1.5707963 + a * (-0.2145988 + a * (0.08897899 + a * (-0.0501743 + a * (0.03089188 + a * (-0.0170881 + a * (0.00667009 + a * (-0.001262491)))))));
    let r = sqrt(1.0 - a) * p;
    if (x >= 0.0) { return r; }
    return 3.14159265 - r;
}

@compute @workgroup_size(64)
fn bends_first(@builtin(global_invocation_id) gid: vec3<u32>) {
    bend(gid.x, true);
}

@compute @workgroup_size(64)
fn bends_more(@builtin(global_invocation_id) gid: vec3<u32>) {
    bend(gid.x, false);
}

fn bend(k: u32, first: bool) {
    if (k >= P.n_bends) { return; }
    let lk = P.n_springs + k;
    if (first) { lambda[lk] = 0.0; }
    let base = 2u * P.n_springs + 4u * k;
    for (var e = 0u; e < 4u; e = e + 1u) { put_delta(base + e, vec3<f32>(0.0)); }
    if (P.bend_on == 0u) { return; }
    let t = 2u * P.n_springs + 4u * k;
    let id = vec4<u32>(topo[t], topo[t + 1u], topo[t + 2u], topo[t + 3u]);
    let x1 = ld(X(), id.x);
    let x2 = ld(X(), id.y);
    let x3 = ld(X(), id.z);
    let x4 = ld(X(), id.w);
    var n1 = cross(x3 - x1, x4 - x1);
    var n2 = cross(x4 - x2, x3 - x2);
    let l1 = length(n1);
    let l2 = length(n2);
    let e = x4 - x3;
    let le = length(e);
    if (l1 < 1e-6 || l2 < 1e-6 || le < 1e-6) { return; }
    n1 = n1 / l1;
    n2 = n2 / l2;
    let eh = e / le;
    let theta = acos_as(dot(n1, n2));
    let s = -sign(dot(cross(n1, n2), e));
    let g1 = n1 * (s * le);
    let g2 = n2 * (s * le);
    let g3 = (n1 * dot(x1 - x4, eh) + n2 * dot(x2 - x4, eh)) * s;
    let g4 = (n1 * dot(x3 - x1, eh) + n2 * dot(x3 - x2, eh)) * s;
    let w1 = W(id.x);
    let w2 = W(id.y);
    let w3 = W(id.z);
    let w4 = W(id.w);
    var den = w1 * dot(g1, g1) + w2 * dot(g2, g2) + w3 * dot(g3, g3) + w4 * dot(g4, g4);
    let vdot = dot(g1, ld(VP(), id.x)) + dot(g2, ld(VP(), id.y)) + dot(g3, ld(VP(), id.z)) + dot(g4, ld(VP(), id.w));
    den = (1.0 + P.bend_gamma) * den + P.bend_alpha;
    if (den <= 0.0) { return; }
    let dl = -(theta + P.bend_alpha * lambda[lk] + P.bend_gamma * P.dt * vdot) / den;
    lambda[lk] = lambda[lk] + dl;
    put_delta(base, g1 * (w1 * dl));
    put_delta(base + 1u, g2 * (w2 * dl));
    put_delta(base + 2u, g3 * (w3 * dl));
    put_delta(base + 3u, g4 * (w4 * dl));
}

// The corrections of particle i: its constraint slots, body contact and attachments.
fn correction(i: u32) -> vec3<f32> {
    let xi = ld(X(), i);
    let vp = ld(VP(), i);
    let wi = W(i);
    var d = vec3<f32>(0.0);
    let s0 = csr[i];
    let s1 = csr[i + 1u];
    for (var s = s0; s < s1; s = s + 1u) {
        let slot = csr[P.slots_offset + s];
        d = d + vec3<f32>(deltas[3u * slot], deltas[3u * slot + 1u], deltas[3u * slot + 2u]);
    }
    let c0 = 7u * i;
    if (aux[c0 + 6u] > 0.5) {
        let b = vec3<f32>(aux[c0], aux[c0 + 1u], aux[c0 + 2u]);
        let n = vec3<f32>(aux[c0 + 3u], aux[c0 + 4u], aux[c0 + 5u]);
        let c = dot(n, xi - b) - P.radius;
        if (c < 0.0) {
            let vt = vp - n * dot(n, vp);
            let lt = length(vt);
            let lf = max(P.friction * c, -lt * P.dt);
            var df = vec3<f32>(0.0);
            if (lt > 0.0) { df = vt * (lf / lt); }
            d = d + (df - n * c) * P.relax;
        }
    }
    if (P.attach_on != 0u) {
        let a0 = csr[P.attach_start_offset + i];
        let a1 = csr[P.attach_start_offset + i + 1u];
        for (var a = a0; a < a1; a = a + 1u) {
            let q = P.attach_offset + 8u * a;
            let pt = vec3<f32>(aux[q], aux[q + 1u], aux[q + 2u]);
            let nn = vec3<f32>(aux[q + 3u], aux[q + 4u], aux[q + 5u]);
            let ke = aux[q + 6u];
            let kd = aux[q + 7u];
            let c = dot(xi - pt, nn);
            if (c < 0.0 && ke > 0.0) {
                let alpha = 1.0 / (ke * P.dt * P.dt);
                let gamma = kd / (ke * P.dt);
                let den = (1.0 + gamma) * wi * dot(nn, nn) + alpha;
                let dl = -(c + gamma * P.dt * dot(nn, vp)) / den;
                d = d + nn * (wi * dl);
            }
        }
    }
    return d;
}

struct OnTriangle {
    p: vec3<f32>,
    bary: vec3<f32>,
    // whether it lies inside the face (not on an edge or a corner)
    face: bool,
};

// Closest point on triangle abc to p (Ericson 5.1.5), with its barycentric coordinates.
fn closest_on_triangle(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> OnTriangle {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if (d1 <= 0.0 && d2 <= 0.0) { return OnTriangle(a, vec3<f32>(1.0, 0.0, 0.0), false); }
    let bp = p - b;
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if (d3 >= 0.0 && d4 <= d3) { return OnTriangle(b, vec3<f32>(0.0, 1.0, 0.0), false); }
    let vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
        let v = d1 / (d1 - d3);
        return OnTriangle(a + ab * v, vec3<f32>(1.0 - v, v, 0.0), false);
    }
    let cp = p - c;
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if (d6 >= 0.0 && d5 <= d6) { return OnTriangle(c, vec3<f32>(0.0, 0.0, 1.0), false); }
    let vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
        let w = d2 / (d2 - d6);
        return OnTriangle(a + ac * w, vec3<f32>(1.0 - w, 0.0, w), false);
    }
    let va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return OnTriangle(b + (c - b) * w, vec3<f32>(0.0, 1.0 - w, w), false);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    return OnTriangle(a + ab * v + ac * w, vec3<f32>(1.0 - v - w, v, w), true);
}

// Closest points of segments p0p1 and q0q1 (Ericson 5.1.9): their parameters (s, t).
fn closest_segments(p0: vec3<f32>, p1: vec3<f32>, q0: vec3<f32>, q1: vec3<f32>) -> vec2<f32> {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = dot(d1, d1);
    let e = dot(d2, d2);
    let f = dot(d2, r);
    let eps = 1e-12;
    if (a <= eps && e <= eps) { return vec2<f32>(0.0, 0.0); }
    if (a <= eps) { return vec2<f32>(0.0, clamp(f / e, 0.0, 1.0)); }
    let c = dot(d1, r);
    if (e <= eps) { return vec2<f32>(clamp(-c / a, 0.0, 1.0), 0.0); }
    let b = dot(d1, d2);
    let denom = a * e - b * b;
    var s = 0.0;
    if (denom > eps * a * e) { s = clamp((b * f - c * e) / denom, 0.0, 1.0); }
    var t = (b * s + f) / e;
    if (t < 0.0) {
        t = 0.0;
        s = clamp(-c / a, 0.0, 1.0);
    } else if (t > 1.0) {
        t = 1.0;
        s = clamp((b - c) / a, 0.0, 1.0);
    }
    return vec2<f32>(s, t);
}

// Particle i's pull towards its own body part (its drag records, added).
fn own_drag(i: u32, xi: vec3<f32>) -> vec3<f32> {
    var drag = vec3<f32>(0.0);
    for (var k = selfc[i]; k < selfc[i + 1u]; k = k + 1u) {
        let q = P.self_offset + 8u * k;
        if (selfc[q] == 2u) {
            drag = drag + (vec3<f32>(bitcast<f32>(selfc[q + 5u]), bitcast<f32>(selfc[q + 6u]), bitcast<f32>(selfc[q + 7u])) - xi);
        }
    }
    return drag;
}

// Particle i's self contact correction (as selfcontact::particle_correction): averaged over
// the active contacts.
fn self_correction(i: u32) -> vec3<f32> {
    let xi = ld(X(), i);
    var sum = vec3<f32>(0.0);
    var count = 0.0;
    let k0 = selfc[i];
    let k1 = selfc[i + 1u];
    for (var k = k0; k < k1; k = k + 1u) {
        let q = P.self_offset + 8u * k;
        let kind = selfc[q];
        if (kind == 2u) { continue; }
        let f = vec3<f32>(bitcast<f32>(selfc[q + 5u]), bitcast<f32>(selfc[q + 6u]), bitcast<f32>(selfc[q + 7u]));
        let ia = selfc[q + 2u];
        let ib = selfc[q + 3u];
        let ic = selfc[q + 4u];
        let xa = ld(X(), ia);
        let xb = ld(X(), ib);
        let xc = ld(X(), ic);
        if (kind == 0u || kind == 3u) {
            // the point and the triangle in the contact's order
            var pq = xi;
            var t0 = xa;
            var wq = W(i);
            var w0 = W(ia);
            if (kind == 3u) {
                pq = xa;
                t0 = xi;
                wq = W(ia);
                w0 = W(i);
            }
            let nr = cross(xb - t0, xc - t0);
            let l2 = dot(nr, nr);
            if (l2 < 1e-12) { continue; }
            let cp = closest_on_triangle(pq, t0, xb, xc);
            let dv = pq - cp.p;
            let dl = length(dv);
            // GarmentCodeData's contact (a garment that started tangled): only the point moves
            let legacy = f.y > 0.5;
            // apart by more than a frame's reach: no contact (selfcontact::REACH)
            if (dl > 4.0 * P.self_thickness && !legacy) { continue; }
            let side = nr * (f.x / sqrt(l2));
            var nn = side;
            if (!cp.face && dl >= 1e-6 && (legacy || dot(dv, side) >= 0.0)) { nn = dv / dl; }
            let cv = dot(nn, dv) - P.self_thickness;
            if (cv < 0.0 && legacy) {
                sum = sum + nn * (-cv * wq / (wq + w0));
                count = count + 1.0;
            } else if (cv < 0.0) {
                let b = cp.bary;
                let den = wq + b.x * b.x * w0 + b.y * b.y * W(ib) + b.z * b.z * W(ic);
                if (den > 1e-9) {
                    let dlam = -cv / den;
                    if (kind == 0u) {
                        sum = sum + nn * (dlam * wq);
                        count = count + 1.0;
                    } else {
                        // a triangle corner takes part by its barycentric weight
                        sum = sum - nn * (dlam * b.x * w0);
                        count = count + b.x;
                    }
                }
            }
        } else {
            let st = closest_segments(xi, xa, xb, xc);
            let l = mix(xb, xc, st.y) - mix(xi, xa, st.x);
            let dist = length(l);
            if (dist > 4.0 * P.self_thickness) { continue; }
            var dir = f;
            if (dist > 1e-7) { dir = l / dist; }
            if (dot(dir, f) < 0.0) { dir = -dir; }
            let cv = dot(dir, l) - P.self_thickness;
            if (cv < 0.0) {
                let s = st.x;
                let t = st.y;
                let wi = W(i);
                let den = wi * (1.0 - s) * (1.0 - s) + W(ia) * s * s + W(ib) * (1.0 - t) * (1.0 - t) + W(ic) * t * t;
                if (den > 1e-5) {
                    sum = sum + dir * (cv / den * wi * (1.0 - s));
                    count = count + 1.0;
                }
            }
        }
    }
    if (count > 1.0) { sum = sum / count; }
    return sum;
}

// Contacts do not throw particles apart (selfcontact::inelastic): along the contact's move the
// velocity keeps at most the speed it had before.
fn inelastic(v: vec3<f32>, contact: vec3<f32>) -> vec3<f32> {
    let l = length(contact);
    if (l < 1e-9) { return v; }
    let n = contact / l;
    let vn = dot(v, n);
    let cap = max(vn - l / P.dt, 0.0);
    if (vn > cap) { return v - n * (vn - cap); }
    return v;
}

// A particle that the summed corrections left closer to the body surface itself than its
// radius is projected out to that radius (b is the body point pushed out by the thickness).
fn onto_contact_plane(i: u32, x: vec3<f32>) -> vec3<f32> {
    let c0 = 7u * i;
    if (aux[c0 + 6u] > 0.5) {
        let b = vec3<f32>(aux[c0], aux[c0 + 1u], aux[c0 + 2u]);
        let n = vec3<f32>(aux[c0 + 3u], aux[c0 + 4u], aux[c0 + 5u]);
        let c = dot(n, x - b) - (P.radius - P.thickness);
        if (c < 0.0) { return x + n * (-c); }
    }
    return x;
}

// Not the last projection: the springs' and bends' corrections and the drags.
@compute @workgroup_size(64)
fn apply(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= P.n) { return; }
    let x = ld(X(), i);
    var c = vec3<f32>(0.0);
    if (P.self_first == 1u) { c = self_move(i); }
    st(X(), i, x + correction(i) + own_drag(i, x) + c);
}

// The last projection: the same, under the speed limit, and the velocities.
@compute @workgroup_size(64)
fn gather(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= P.n) { return; }
    let xp = ld(XPREV(), i);
    let x = ld(X(), i);
    var c = vec3<f32>(0.0);
    if (P.self_first == 1u) { c = self_move(i); }
    var xn = x + correction(i) + own_drag(i, x) + c;
    // the predicted velocity plus the substep's corrections over dt (in f32 the motion since
    // XPREV loses a substep's gravity at small time steps; see kernels::apply)
    let vp = ld(VP(), i);
    var vel = vp + (xn - (xp + vp * P.dt)) / P.dt;
    let s = length(vel);
    if (P.max_velocity_cm_s > 0.0 && s > P.max_velocity_cm_s) {
        vel = vel * (P.max_velocity_cm_s / s);
        xn = xp + vel * P.dt;
    }
    if (P.self_first == 1u) { vel = inelastic(vel, c); }
    st(X(), i, xn);
    st(V(), i, vel);
}

// Self contacts on the positions the other corrections reached (they read other particles'
// positions, so they are found in a pass of their own and applied in the next).
@compute @workgroup_size(64)
fn self_contacts(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= P.n) { return; }
    let c = self_correction(i);
    let o = 3u * i;
    selfd[o] = c.x;
    selfd[o + 1u] = c.y;
    selfd[o + 2u] = c.z;
}

fn self_move(i: u32) -> vec3<f32> {
    let o = 3u * i;
    return vec3<f32>(selfd[o], selfd[o + 1u], selfd[o + 2u]);
}

// After `apply`: the self contacts' moves, then the body's floor.
@compute @workgroup_size(64)
fn self_apply(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= P.n) { return; }
    var c = self_move(i);
    if (P.self_first == 1u) { c = vec3<f32>(0.0); }
    st(X(), i, onto_contact_plane(i, ld(X(), i) + c));
}

// After `gather`: the same, and the velocities (inelastic contacts).
@compute @workgroup_size(64)
fn self_apply_last(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= P.n) { return; }
    var c = self_move(i);
    if (P.self_first == 1u) { c = vec3<f32>(0.0); }
    var xn = ld(X(), i) + c;
    var vel = inelastic(ld(V(), i) + c / P.dt, c);
    let xc = onto_contact_plane(i, xn);
    if (any(xc != xn)) {
        vel = vel + (xc - xn) / P.dt;
        xn = xc;
    }
    st(X(), i, xn);
    st(V(), i, vel);
}
