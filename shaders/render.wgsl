// Offscreen rendering of a draped garment on its body (the renders stage, crates/render/src/gpu.rs).
// Perspective camera, two-sided diffuse shading from point lights plus a soft ambient term and a
// weak specular highlight; colours per vertex (the garment per panel, the body one neutral grey).
// Positions in metres.

struct Scene {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // xyz position (m), w intensity
    lights: array<vec4<f32>, 8>,
    // x: number of lights, y: ambient
    counts: vec4<f32>,
};

@group(0) @binding(0) var<uniform> scene: Scene;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = scene.view_proj * vec4<f32>(v.position, 1.0);
    out.world = v.position;
    out.normal = v.normal;
    out.colour = v.colour;
    return out;
}

@fragment
fn fs_main(f: VertexOut) -> @location(0) vec4<f32> {
    let to_eye = normalize(scene.eye.xyz - f.world);
    var n = f.normal;
    let len = length(n);
    if (len > 1e-12) {
        n = n / len;
    } else {
        n = to_eye;
    }
    // two-sided: the side that faces the camera is lit
    if (dot(n, to_eye) < 0.0) {
        n = -n;
    }
    let count = u32(scene.counts.x);
    var diffuse = 0.0;
    var specular = 0.0;
    for (var i = 0u; i < count; i = i + 1u) {
        // no fall-off with distance: each light adds at most its intensity
        let l = normalize(scene.lights[i].xyz - f.world);
        let falloff = scene.lights[i].w;
        diffuse = diffuse + max(dot(n, l), 0.0) * falloff;
        let h = normalize(l + to_eye);
        specular = specular + pow(max(dot(n, h), 0.0), 32.0) * falloff;
    }
    let shade = scene.counts.y + diffuse;
    let rgb = f.colour.rgb * shade + vec3<f32>(0.08 * specular);
    return vec4<f32>(min(rgb, vec3<f32>(1.0)), 1.0);
}
