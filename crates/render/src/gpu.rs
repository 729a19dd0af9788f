//! Offscreen perspective rendering through wgpu (any Vulkan, Metal or DX12 adapter; Mesa's
//! lavapipe where there is no GPU): the front and back images of a drape on its body, with
//! GarmentCode's camera. Positions in metres, y up; the caller scales garments from cm.
//!
//! Each mesh is drawn with smooth normals (area-weighted over its faces) and one colour per
//! face, so a garment coloured by panel keeps sharp panel borders. Shading is two-sided: a
//! garment's inside shows where the camera sees it. The background is white with alpha 0, as
//! GarmentCode's renders.

use crate::camera::Camera;
use bytemuck::{Pod, Zeroable};
use std::fmt;
use wgpu::util::DeviceExt;

mod maps;
pub use maps::{
    depth_preview, labels_preview, mask_preview, LabelledMesh, Labels, Maps, BACKGROUND,
    MAPS_SHADER,
};

/// The shader (shaders/render.wgsl).
pub const SHADER: &str = include_str!("../../../shaders/render.wgsl");

/// The most point lights a scene takes.
pub const MAX_LIGHTS: usize = 8;

/// A triangle mesh and its colours (linear RGB in 0..1).
pub struct Mesh<'a> {
    /// Vertex positions (m, world coordinates, as the camera's).
    pub positions: &'a [[f32; 3]],
    /// Triangles, as indices into `positions`.
    pub faces: &'a [[u32; 3]],
    /// Its colours.
    pub colours: Colours<'a>,
}

/// How a mesh is coloured.
pub enum Colours<'a> {
    /// One colour for the whole mesh (the body).
    Uniform([f32; 3]),
    /// One colour per face (the garment by panel).
    PerFace(&'a [[f32; 3]]),
}

/// A point light: position (m) and intensity (the most it adds to a surface facing it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Where the light is (m).
    pub position: [f32; 3],
    /// The most it adds to the shade of a surface facing it (a factor on the surface's colour).
    pub intensity: f32,
}

/// GarmentCode's five point lights (pythonrender.py), all of one intensity.
pub fn garmentcode_lights(intensity: f32) -> Vec<Light> {
    [
        [1.60614, 1.5341, 1.23701],
        [1.31844, 1.92831, -2.52238],
        [-2.80522, 1.2594, 2.34624],
        [0.160261, 1.81789, 3.52215],
        [-2.65752, 1.41194, -1.26328],
    ]
    .into_iter()
    .map(|position| Light {
        position,
        intensity,
    })
    .collect()
}

/// An RGBA image, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// 8-bit RGB as the shader writes it (no sRGB conversion) and alpha, four bytes a pixel,
    /// rows top to bottom.
    pub rgba: Vec<u8>,
}

impl Image {
    /// The pixel at column `x`, row `y` (from the top).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = 4 * (y as usize * self.width as usize + x as usize);
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// PNG bytes (RGBA, 8 bit).
    pub fn to_png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width, self.height);
            enc.set_color(png::ColorType::Rgba);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header().expect("png header into memory");
            w.write_image_data(&self.rgba)
                .expect("png data into memory");
        }
        out
    }

    /// Reads an 8-bit RGBA or RGB PNG.
    pub fn from_png(bytes: &[u8]) -> Result<Self, String> {
        let (info, buf) = decode_png(bytes)?;
        if info.bit_depth != png::BitDepth::Eight {
            return Err(format!("{:?} bits per channel, not 8", info.bit_depth));
        }
        let rgba = match info.color_type {
            png::ColorType::Rgba => buf,
            png::ColorType::Rgb => buf
                .chunks(3)
                .flat_map(|c| [c[0], c[1], c[2], 255])
                .collect(),
            other => return Err(format!("colour type {other:?}, not RGB or RGBA")),
        };
        Ok(Self {
            width: info.width,
            height: info.height,
            rgba,
        })
    }

    /// A smaller copy whose longer side is at most `max_side` (box filter over whole source
    /// pixels, colours weighted by opacity); the image itself when it is small enough.
    pub fn thumbnail(&self, max_side: u32) -> Image {
        let k = self.width.max(self.height).div_ceil(max_side.max(1)).max(1);
        if k == 1 {
            return self.clone();
        }
        let (w, h) = (self.width.div_ceil(k), self.height.div_ceil(k));
        let mut rgba = Vec::with_capacity(4 * (w * h) as usize);
        for ty in 0..h {
            for tx in 0..w {
                let (mut acc, mut alpha, mut count) = ([0f64; 3], 0f64, 0f64);
                for y in ty * k..((ty + 1) * k).min(self.height) {
                    for x in tx * k..((tx + 1) * k).min(self.width) {
                        let p = self.pixel(x, y);
                        let a = p[3] as f64;
                        for c in 0..3 {
                            acc[c] += p[c] as f64 * a;
                        }
                        alpha += a;
                        count += 1.0;
                    }
                }
                for c in acc {
                    rgba.push(if alpha > 0.0 {
                        (c / alpha).round() as u8
                    } else {
                        255
                    });
                }
                rgba.push((alpha / count).round() as u8);
            }
        }
        Image {
            width: w,
            height: h,
            rgba,
        }
    }

    /// Pixels with any opacity.
    pub fn covered(&self) -> usize {
        self.rgba.chunks(4).filter(|p| p[3] > 0).count()
    }
}

#[cfg(test)]
mod tests {
    use super::Image;

    #[test]
    fn thumbnails_average_what_they_cover() {
        // 4×2: left half opaque red, right half transparent
        let mut rgba = Vec::new();
        for _y in 0..2 {
            for x in 0..4 {
                rgba.extend(if x < 2 {
                    [200, 0, 0, 255]
                } else {
                    [255, 255, 255, 0]
                });
            }
        }
        let img = Image {
            width: 4,
            height: 2,
            rgba,
        };
        let t = img.thumbnail(2);
        assert_eq!((t.width, t.height), (2, 1));
        assert_eq!(t.pixel(0, 0), [200, 0, 0, 255]);
        assert_eq!(t.pixel(1, 0)[3], 0);
        assert_eq!(img.thumbnail(10), img);
        let back = Image::from_png(&img.to_png()).unwrap();
        assert_eq!(back, img);
    }

    /// A member of a struct as laid out in memory (bytes), with its `@location` where it has one.
    #[derive(Debug, PartialEq)]
    struct Member {
        name: String,
        offset: usize,
        size: usize,
        location: Option<u32>,
    }

    impl Member {
        fn new(name: &str, offset: usize, size: usize) -> Member {
            Member {
                name: name.to_string(),
                offset,
                size,
                location: None,
            }
        }
    }

    /// A struct of render.wgsl as naga lays it out: its members and its whole size (bytes).
    fn wgsl_struct(name: &str) -> (Vec<Member>, usize) {
        let module = naga::front::wgsl::parse_str(super::SHADER).expect("render.wgsl parses");
        let (members, span) = module
            .types
            .iter()
            .find_map(|(_, t)| match (&t.name, &t.inner) {
                (Some(n), naga::TypeInner::Struct { members, span }) if n == name => {
                    Some((members.clone(), *span))
                }
                _ => None,
            })
            .unwrap_or_else(|| panic!("render.wgsl has a struct {name}"));
        let members = members
            .iter()
            .map(|m| {
                let size = module.types[m.ty].inner.size(module.to_ctx()) as usize;
                let location = match m.binding {
                    Some(naga::Binding::Location { location, .. }) => Some(location),
                    _ => None,
                };
                Member {
                    name: m.name.clone().expect("a named member"),
                    offset: m.offset as usize,
                    size,
                    location,
                }
            })
            .collect();
        (members, span as usize)
    }

    /// The uniform the renderer writes is render.wgsl's `Scene` byte for byte (its light array
    /// MAX_LIGHTS long), and its vertices are `VertexIn`'s locations 0, 1, 2 in the order, sizes
    /// and packed offsets that the pipeline's vertex layout gives them.
    #[test]
    fn the_uniform_and_the_vertices_match_render_wgsl() {
        use super::{SceneUniform, Vertex, MAX_LIGHTS, VERTEX_ATTRIBUTES};
        use std::mem::{offset_of, size_of, size_of_val};
        let u = SceneUniform {
            view_proj: [[0.0; 4]; 4],
            eye: [0.0; 4],
            lights: [[0.0; 4]; MAX_LIGHTS],
            counts: [0.0; 4],
        };
        let rust = vec![
            Member::new(
                "view_proj",
                offset_of!(SceneUniform, view_proj),
                size_of_val(&u.view_proj),
            ),
            Member::new("eye", offset_of!(SceneUniform, eye), size_of_val(&u.eye)),
            Member::new(
                "lights",
                offset_of!(SceneUniform, lights),
                size_of_val(&u.lights),
            ),
            Member::new(
                "counts",
                offset_of!(SceneUniform, counts),
                size_of_val(&u.counts),
            ),
        ];
        let (scene, span) = wgsl_struct("Scene");
        assert_eq!(rust, scene);
        assert_eq!(size_of::<SceneUniform>(), span);
        assert_eq!(span % 16, 0, "a uniform's size is a multiple of 16 bytes");
        // the vertex buffer: each attribute at its field's offset with its field's size, at the
        // location of the VertexIn member of that name and size
        let (vertex_in, _) = wgsl_struct("VertexIn");
        let v = Vertex {
            position: [0.0; 3],
            normal: [0.0; 3],
            colour: [0.0; 4],
        };
        let fields = [
            (
                "position",
                offset_of!(Vertex, position),
                size_of_val(&v.position),
            ),
            ("normal", offset_of!(Vertex, normal), size_of_val(&v.normal)),
            ("colour", offset_of!(Vertex, colour), size_of_val(&v.colour)),
        ];
        assert_eq!(VERTEX_ATTRIBUTES.len(), fields.len());
        assert_eq!(vertex_in.len(), fields.len());
        for (a, (name, offset, size)) in VERTEX_ATTRIBUTES.iter().zip(fields) {
            assert_eq!(
                (a.offset as usize, a.format.size() as usize),
                (offset, size),
                "{name}"
            );
            let wgsl = vertex_in
                .iter()
                .find(|m| m.location == Some(a.shader_location))
                .unwrap_or_else(|| panic!("VertexIn has @location({})", a.shader_location));
            assert_eq!(
                (wgsl.name.as_str(), wgsl.size),
                (name, size),
                "@location({})",
                a.shader_location
            );
        }
        let packed: usize = fields.iter().map(|f| f.2).sum();
        assert_eq!(size_of::<Vertex>(), packed, "the array stride: no padding");
    }
}

/// Why a render could not be made.
#[derive(Debug)]
pub enum RenderError {
    /// wgpu found no adapter (no Vulkan, Metal or DX12 driver).
    NoAdapter(String),
    /// The adapter gave no device.
    Device(String),
    /// The adapter refused the image size.
    Size(String),
    /// The rendered image could not be read back from the device.
    Readback(String),
    /// What was given to draw is not drawable (the message says why).
    Input(String),
}

impl fmt::Display for RenderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoAdapter(e) => write!(
                f,
                "no wgpu adapter ({e}); without a GPU install Mesa's lavapipe (Debian/Ubuntu: mesa-vulkan-drivers)"
            ),
            Self::Device(e) => write!(f, "cannot open the wgpu device: {e}"),
            Self::Size(e) => write!(f, "{e}"),
            Self::Readback(e) => write!(f, "cannot read the image back: {e}"),
            Self::Input(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for RenderError {}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    colour: [f32; 4],
}

/// The vertex buffer's layout: `Vertex`'s fields at render.wgsl's `VertexIn` locations.
const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 3] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x4];

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct SceneUniform {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    lights: [[f32; 4]; MAX_LIGHTS],
    counts: [f32; 4],
}

impl SceneUniform {
    fn new(camera: &Camera, lights: &[Light], ambient: f32, aspect: f32) -> SceneUniform {
        let mut uniform = SceneUniform {
            view_proj: camera.view_proj(aspect),
            eye: [camera.eye[0], camera.eye[1], camera.eye[2], 1.0],
            lights: [[0.0; 4]; MAX_LIGHTS],
            counts: [lights.len().min(MAX_LIGHTS) as f32, ambient, 0.0, 0.0],
        };
        for (slot, l) in uniform.lights.iter_mut().zip(lights) {
            *slot = [l.position[0], l.position[1], l.position[2], l.intensity];
        }
        uniform
    }
}

/// What one image is drawn into and read back from: the colour target (and its multisampled
/// twin), the depth buffer and the buffer it is copied to.
struct Targets {
    size: wgpu::Extent3d,
    target: wgpu::Texture,
    target_view: wgpu::TextureView,
    msaa_view: Option<wgpu::TextureView>,
    depth_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    /// Bytes per row of `readback` (rows are aligned for the copy).
    row: u32,
}

impl Targets {
    fn new(dev: &wgpu::Device, width: u32, height: u32, samples: u32) -> Targets {
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let texture = |label, format, samples, usage| {
            dev.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size,
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let target = texture(
            "target",
            COLOUR_FORMAT,
            1,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let target_view = target.create_view(&Default::default());
        let msaa_view = (samples > 1).then(|| {
            texture(
                "msaa",
                COLOUR_FORMAT,
                samples,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let depth_view = texture(
            "depth",
            DEPTH_FORMAT,
            samples,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        )
        .create_view(&Default::default());
        let row = (4 * width).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: row as u64 * height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Targets {
            size,
            target,
            target_view,
            msaa_view,
            depth_view,
            readback,
            row,
        }
    }

    /// The render pass: white and transparent where nothing is drawn, depth cleared, resolved
    /// into the target when multisampled.
    fn begin_pass<'e>(&'e self, enc: &'e mut wgpu::CommandEncoder) -> wgpu::RenderPass<'e> {
        let (view, resolve) = match &self.msaa_view {
            Some(m) => (m, Some(&self.target_view)),
            None => (&self.target_view, None),
        };
        enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("render"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: 1.0,
                        g: 1.0,
                        b: 1.0,
                        a: 0.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        })
    }

    fn copy_to_readback(&self, enc: &mut wgpu::CommandEncoder) {
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.target,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.row),
                    rows_per_image: Some(self.size.height),
                },
            },
            self.size,
        );
    }

    /// The image's RGBA bytes, rows packed, once the submitted copy is done.
    fn read_back(&self, dev: &wgpu::Device) -> Result<Vec<u8>, RenderError> {
        let (width, height) = (self.size.width as usize, self.size.height as usize);
        read_rows(dev, &self.readback, self.row, 4 * width, height)
    }
}

const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// A wgpu device with the render pipeline; one per process is enough (renders may run from
/// several threads at once).
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    samples: u32,
    max_size: u32,
    adapter: String,
    /// The depth, normal and label maps' pipeline.
    maps: maps::MapsPipeline,
}

impl Renderer {
    /// Opens the first adapter wgpu offers (WGPU_BACKEND picks the backend), software ones
    /// included.
    pub fn new() -> Result<Self, RenderError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        }))
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("garmentgen render"),
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        // 4× multisampling where both formats allow it
        let ok4 = |f| {
            adapter
                .get_texture_format_features(f)
                .flags
                .sample_count_supported(4)
        };
        let samples = if ok4(COLOUR_FORMAT) && ok4(DEPTH_FORMAT) {
            4
        } else {
            1
        };
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let layout = uniform_layout(&device, "scene");
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("render"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let attributes = VERTEX_ATTRIBUTES;
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("render"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attributes,
                })],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(depth_test()),
            multisample: wgpu::MultisampleState {
                count: samples,
                mask: !0,
                alpha_to_coverage_enabled: false,
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_main"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: COLOUR_FORMAT,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Ok(Self {
            max_size: device.limits().max_texture_dimension_2d,
            maps: maps::MapsPipeline::new(&device),
            device,
            queue,
            pipeline,
            layout,
            samples,
            adapter: format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type),
        })
    }

    /// The adapter's name, backend and type, for logs and tables.
    pub fn adapter(&self) -> &str {
        &self.adapter
    }

    /// Samples per pixel (4 where the adapter allows multisampling).
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// An image size the device takes.
    fn check_size(&self, width: u32, height: u32) -> Result<(), RenderError> {
        if width == 0 || height == 0 || width > self.max_size || height > self.max_size {
            return Err(RenderError::Size(format!(
                "image {width}×{height}: each side must be 1..={}",
                self.max_size
            )));
        }
        Ok(())
    }

    /// Renders `meshes` through `camera` into a `width`×`height` image.
    pub fn render(
        &self,
        meshes: &[Mesh],
        camera: &Camera,
        lights: &[Light],
        ambient: f32,
        width: u32,
        height: u32,
    ) -> Result<Image, RenderError> {
        self.check_size(width, height)?;
        let vertices = vertices(meshes);
        let dev = &self.device;
        let uniform = SceneUniform::new(camera, lights, ambient, width as f32 / height as f32);
        let bind = uniform_bind_group(dev, &self.layout, "scene", bytemuck::bytes_of(&uniform));
        let targets = Targets::new(dev, width, height, self.samples);
        let vbuf = (!vertices.is_empty()).then(|| {
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("vertices"),
                contents: bytemuck::cast_slice(&vertices),
                usage: wgpu::BufferUsages::VERTEX,
            })
        });
        let mut enc = dev.create_command_encoder(&Default::default());
        {
            let mut pass = targets.begin_pass(&mut enc);
            if let Some(vbuf) = &vbuf {
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &bind, &[]);
                pass.set_vertex_buffer(0, vbuf.slice(..));
                pass.draw(0..vertices.len() as u32, 0..1);
            }
        }
        targets.copy_to_readback(&mut enc);
        self.queue.submit([enc.finish()]);
        let rgba = targets.read_back(dev)?;
        Ok(Image {
            width,
            height,
            rgba,
        })
    }
}

/// The bind group layout of a pass's scene: one uniform buffer at binding 0, read by both
/// shader stages.
fn uniform_layout(device: &wgpu::Device, label: &str) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    })
}

/// A uniform buffer holding `bytes`, bound on `layout` (see [`uniform_layout`]).
fn uniform_bind_group(
    dev: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    label: &str,
    bytes: &[u8],
) -> wgpu::BindGroup {
    let buffer = dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytes,
        usage: wgpu::BufferUsages::UNIFORM,
    });
    dev.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: buffer.as_entire_binding(),
        }],
    })
}

/// The depth test of every pass: the nearer surface wins, and is written.
fn depth_test() -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(true),
        depth_compare: Some(wgpu::CompareFunction::Less),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

/// `height` rows of `packed` bytes from `buffer`, whose rows are `row` bytes apart (aligned for
/// the copy), once the submitted copy into it is done.
fn read_rows(
    dev: &wgpu::Device,
    buffer: &wgpu::Buffer,
    row: u32,
    packed: usize,
    height: usize,
) -> Result<Vec<u8>, RenderError> {
    let slice = buffer.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    dev.poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    rx.recv()
        .map_err(|e| RenderError::Readback(e.to_string()))?
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    let mut out = Vec::with_capacity(packed * height);
    {
        let data = slice
            .get_mapped_range()
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        for r in 0..height {
            let start = r * row as usize;
            out.extend_from_slice(&data[start..start + packed]);
        }
    }
    buffer.unmap();
    Ok(out)
}

/// A PNG's frame (size, colour type, bit depth) and its samples, rows packed.
fn decode_png(bytes: &[u8]) -> Result<(png::OutputInfo, Vec<u8>), String> {
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .map_err(|e| e.to_string())?;
    let mut buf = vec![0; reader.output_buffer_size().ok_or("png too large")?];
    let info = reader.next_frame(&mut buf).map_err(|e| e.to_string())?;
    buf.truncate(info.buffer_size());
    Ok((info, buf))
}

/// The unwelded vertex list of `meshes`: three vertices per face, with the mesh's smooth
/// normals and the face's colour. Faces with an out-of-range index are skipped.
fn vertices(meshes: &[Mesh]) -> Vec<Vertex> {
    let mut out = Vec::new();
    for m in meshes {
        let n = m.positions.len();
        let normals = smooth_normals(m.positions, m.faces);
        for (f, face) in m.faces.iter().enumerate() {
            if face.iter().any(|&i| i as usize >= n) {
                continue;
            }
            let c = match &m.colours {
                Colours::Uniform(c) => *c,
                Colours::PerFace(cs) => cs.get(f).copied().unwrap_or([0.5; 3]),
            };
            for &i in face {
                out.push(Vertex {
                    position: m.positions[i as usize],
                    normal: normals[i as usize],
                    colour: [c[0], c[1], c[2], 1.0],
                });
            }
        }
    }
    out
}

/// Area-weighted vertex normals (not normalised; the shader does that). Meshes must be
/// consistently oriented, as box meshes and bodies are; the shading is two-sided either way.
pub fn smooth_normals(positions: &[[f32; 3]], faces: &[[u32; 3]]) -> Vec<[f32; 3]> {
    let n = positions.len();
    let mut acc = vec![[0.0f32; 3]; n];
    for face in faces {
        if face.iter().any(|&i| i as usize >= n) {
            continue;
        }
        let [a, b, c] = face.map(|i| positions[i as usize]);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let fnorm = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        for &i in face {
            let s = &mut acc[i as usize];
            for k in 0..3 {
                s[k] += fnorm[k];
            }
        }
    }
    acc
}
