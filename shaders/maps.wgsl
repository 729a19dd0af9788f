// Per-pixel maps of a scene through a camera (crates/render/src/gpu/maps.rs): the depth along the
// camera's axis and the surface normal in the camera's frame (OpenCV's axes: x right, y down,
// z forward), and the label of the face seen. No shading, no multisampling: every pixel is
// the one surface its centre sees. Positions in metres.

struct MapScene {
    view_proj: mat4x4<f32>,
    // world to camera (OpenGL's axes: x right, y up, z back)
    view: mat4x4<f32>,
};

@group(0) @binding(0) var<uniform> scene: MapScene;

struct MapVertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) label: u32,
};

struct MapVertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) camera: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) label: u32,
};

@vertex
fn vs_maps(v: MapVertexIn) -> MapVertexOut {
    var out: MapVertexOut;
    out.clip = scene.view_proj * vec4<f32>(v.position, 1.0);
    out.camera = (scene.view * vec4<f32>(v.position, 1.0)).xyz;
    out.normal = (scene.view * vec4<f32>(v.normal, 0.0)).xyz;
    out.label = v.label;
    return out;
}

struct MapsOut {
    // x: depth along the camera's axis (m); yzw: the unit normal, facing the camera
    @location(0) geometry: vec4<f32>,
    @location(1) label: u32,
};

@fragment
fn fs_maps(f: MapVertexOut) -> MapsOut {
    // OpenGL's camera axes to OpenCV's
    let p = vec3<f32>(f.camera.x, -f.camera.y, -f.camera.z);
    var n = vec3<f32>(f.normal.x, -f.normal.y, -f.normal.z);
    let len = length(n);
    if (len > 1e-12) {
        n = n / len;
    } else {
        n = -normalize(p);
    }
    // two-sided, as the shading: the side the camera sees
    if (dot(n, p) > 0.0) {
        n = -n;
    }
    var out: MapsOut;
    out.geometry = vec4<f32>(p.z, n);
    out.label = f.label;
    return out;
}
