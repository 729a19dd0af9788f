//! Per-pixel maps of a scene through a camera, for learning methods that take depth, normals
//! or segmentation: per pixel, the depth of the surface its centre sees along the camera's axis
//! (m), that surface's unit normal in the camera's frame, turned to face the camera, and the
//! label of its face. The camera's frame is OpenCV's (x right, y down, z forward), as
//! `cameras.json`'s R and t; rows top to bottom, pixel (0, 0) the top-left one. No
//! multisampling: a pixel is one surface, never a blend of two.

use super::{
    decode_png, depth_test, read_rows, smooth_normals, uniform_bind_group, uniform_layout, Image,
    RenderError, Renderer, DEPTH_FORMAT,
};
use crate::camera::Camera;
use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

/// The shader (shaders/maps.wgsl).
pub const MAPS_SHADER: &str = include_str!("../../../../shaders/maps.wgsl");

/// The label of a pixel that sees nothing.
pub const BACKGROUND: u32 = 0;

/// A triangle mesh and the labels of its faces (each at least 1: 0 is [`BACKGROUND`]).
pub struct LabelledMesh<'a> {
    /// Vertex positions (m, world coordinates, as the camera's).
    pub positions: &'a [[f32; 3]],
    /// Triangles, as indices into `positions`.
    pub faces: &'a [[u32; 3]],
    /// Its labels.
    pub labels: Labels<'a>,
}

/// How a mesh's faces are labelled.
pub enum Labels<'a> {
    /// One label for every face (the body, or a garment as one).
    Uniform(u32),
    /// One label per face (a garment by panel, a body by part).
    PerFace(&'a [u32]),
}

/// The maps of one view, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Maps {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// Per pixel: the depth of the surface seen along the camera's axis (m; 0 where nothing
    /// is seen).
    pub depth_m: Vec<f32>,
    /// Per pixel: the surface's unit normal in the camera's frame (OpenCV's axes), facing the
    /// camera; zero where nothing is seen.
    pub normals: Vec<[f32; 3]>,
    /// Per pixel: the label of the face seen ([`BACKGROUND`] where none).
    pub labels: Vec<u32>,
}

impl Maps {
    /// The depth map as a 16-bit greyscale PNG in millimetres (0: nothing seen; depths past
    /// 65.535 m are clamped there).
    pub fn depth_png_mm(&self) -> Result<Vec<u8>, RenderError> {
        let mm: Vec<u16> = self
            .depth_m
            .iter()
            .map(|&d| (d * 1000.0).round().clamp(0.0, u16::MAX as f32) as u16)
            .collect();
        grey16_png(self.width, self.height, &mm)
    }

    /// The normal map as an RGBA PNG: each component n in -1..1 as round((n + 1) / 2 × 255),
    /// alpha 255 where a surface is seen, 0 (and RGB 0) where not.
    pub fn normals_png(&self) -> Result<Vec<u8>, RenderError> {
        let mut rgba = Vec::with_capacity(4 * self.normals.len());
        for (n, &l) in self.normals.iter().zip(&self.labels) {
            if l == BACKGROUND {
                rgba.extend([0u8; 4]);
            } else {
                rgba.extend(n.map(|c| ((c.clamp(-1.0, 1.0) + 1.0) * 127.5).round() as u8));
                rgba.push(255);
            }
        }
        encode_png(
            self.width,
            self.height,
            png::ColorType::Rgba,
            png::BitDepth::Eight,
            &rgba,
        )
    }

    /// The label map as a 16-bit greyscale PNG (an error for a label over 65535).
    pub fn labels_png(&self) -> Result<Vec<u8>, RenderError> {
        let labels = self
            .labels
            .iter()
            .map(|&l| u16::try_from(l))
            .collect::<Result<Vec<u16>, _>>()
            .map_err(|_| RenderError::Input("a label over 65535 in a 16-bit map".into()))?;
        grey16_png(self.width, self.height, &labels)
    }
}

impl Maps {
    /// An 8-bit greyscale PNG of one class per pixel: `class_of` its label (it is given 0 for
    /// the background too).
    pub fn classes_png(&self, class_of: impl Fn(u32) -> u8) -> Result<Vec<u8>, RenderError> {
        let classes: Vec<u8> = self.labels.iter().map(|&l| class_of(l)).collect();
        encode_png(
            self.width,
            self.height,
            png::ColorType::Grayscale,
            png::BitDepth::Eight,
            &classes,
        )
    }
}

/// The width, height and samples of a greyscale PNG of `depth` bits (8: the mask; 16: the
/// depth and label maps).
fn decode_grey(bytes: &[u8], depth: png::BitDepth) -> Result<(u32, u32, Vec<u16>), String> {
    let (info, buf) = decode_png(bytes)?;
    if (info.color_type, info.bit_depth) != (png::ColorType::Grayscale, depth) {
        return Err(format!(
            "{:?} {:?}, not {depth:?}-bit greyscale",
            info.color_type, info.bit_depth
        ));
    }
    let samples = match depth {
        png::BitDepth::Sixteen => buf
            .chunks_exact(2)
            .map(|b| u16::from_be_bytes([b[0], b[1]]))
            .collect(),
        _ => buf.iter().map(|&b| b as u16).collect(),
    };
    Ok((info.width, info.height, samples))
}

/// A picture of a depth map PNG ([`Maps::depth_png_mm`]) to look at: the nearest depth it
/// holds dark, the farthest light, transparent where nothing is seen.
pub fn depth_preview(png_bytes: &[u8]) -> Result<Image, String> {
    let (width, height, mm) = decode_grey(png_bytes, png::BitDepth::Sixteen)?;
    let seen = mm.iter().copied().filter(|&d| d > 0);
    let (near, far) = seen.fold((u16::MAX, 0), |(a, b), d| (a.min(d), b.max(d)));
    let span = far.saturating_sub(near).max(1) as f32;
    let rgba = mm
        .iter()
        .flat_map(|&d| {
            if d == 0 {
                [255, 255, 255, 0]
            } else {
                let g = (30.0 + 200.0 * (d - near) as f32 / span) as u8;
                [g, g, g, 255]
            }
        })
        .collect();
    Ok(Image {
        width,
        height,
        rgba,
    })
}

/// A picture of a label map PNG ([`Maps::labels_png`]) to look at: labels under
/// `first_grey` in the panel palette (the renders' colours of panels 1, 2, ...), the others
/// (body parts) in greys, transparent where nothing is seen.
pub fn labels_preview(png_bytes: &[u8], first_grey: u32) -> Result<Image, String> {
    let (width, height, labels) = decode_grey(png_bytes, png::BitDepth::Sixteen)?;
    let palette = crate::PANEL_PALETTE;
    let rgba = labels
        .iter()
        .flat_map(|&l| {
            let l = l as u32;
            if l == BACKGROUND {
                return [255, 255, 255, 0];
            }
            let c = if l < first_grey {
                palette[(l as usize - 1) % palette.len()].map(|c| (c * 255.0) as u8)
            } else {
                let g = 110 + ((l - first_grey) * 23 % 100) as u8;
                [g, g, g]
            };
            [c[0], c[1], c[2], 255]
        })
        .collect();
    Ok(Image {
        width,
        height,
        rgba,
    })
}

/// A picture of a class PNG ([`Maps::classes_png`], 8-bit greyscale: the renders stage's
/// mask, 0 background, 1 body, 2 garment) to look at: the background transparent, class 1
/// grey, class 2 orange, any other magenta.
pub fn mask_preview(png_bytes: &[u8]) -> Result<Image, String> {
    let (width, height, classes) = decode_grey(png_bytes, png::BitDepth::Eight)?;
    let rgba = classes
        .iter()
        .flat_map(|&c| match c {
            0 => [255, 255, 255, 0],
            1 => [150, 150, 150, 255],
            2 => [230, 120, 30, 255],
            _ => [230, 0, 230, 255],
        })
        .collect();
    Ok(Image {
        width,
        height,
        rgba,
    })
}

fn grey16_png(width: u32, height: u32, values: &[u16]) -> Result<Vec<u8>, RenderError> {
    let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_be_bytes()).collect();
    encode_png(
        width,
        height,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
        &bytes,
    )
}

fn encode_png(
    width: u32,
    height: u32,
    colour: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> Result<Vec<u8>, RenderError> {
    let err = |e: png::EncodingError| RenderError::Input(format!("PNG: {e}"));
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(colour);
        enc.set_depth(depth);
        let mut writer = enc.write_header().map_err(err)?;
        writer.write_image_data(data).map_err(err)?;
    }
    Ok(out)
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct MapVertex {
    position: [f32; 3],
    normal: [f32; 3],
    label: u32,
}

/// `MapVertex`'s fields at maps.wgsl's `MapVertexIn` locations.
const MAP_VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 3] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32];

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct MapSceneUniform {
    view_proj: [[f32; 4]; 4],
    view: [[f32; 4]; 4],
}

const GEOMETRY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
const LABEL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;

/// The maps' render pipeline and its bind group layout.
pub(super) struct MapsPipeline {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
}

impl MapsPipeline {
    pub(super) fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("maps.wgsl"),
            source: wgpu::ShaderSource::Wgsl(MAPS_SHADER.into()),
        });
        let layout = uniform_layout(device, "maps scene");
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("maps"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let attributes = MAP_VERTEX_ATTRIBUTES;
        let target = |format| {
            Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })
        };
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("maps"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_maps"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<MapVertex>() as u64,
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
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_maps"),
                compilation_options: Default::default(),
                targets: &[target(GEOMETRY_FORMAT), target(LABEL_FORMAT)],
            }),
            multiview_mask: None,
            cache: None,
        });
        Self { pipeline, layout }
    }
}

/// The unwelded vertex list of `meshes`: three vertices per face, with the mesh's smooth
/// normals and the face's label. Faces with an out-of-range index are skipped; a label of 0 or
/// a per-face list of the wrong length is an error.
fn map_vertices(meshes: &[LabelledMesh]) -> Result<Vec<MapVertex>, RenderError> {
    let mut out = Vec::new();
    for (m_index, m) in meshes.iter().enumerate() {
        if let Labels::PerFace(l) = &m.labels {
            if l.len() != m.faces.len() {
                return Err(RenderError::Input(format!(
                    "mesh {m_index}: {} labels for {} faces",
                    l.len(),
                    m.faces.len()
                )));
            }
        }
        let n = m.positions.len();
        let normals = smooth_normals(m.positions, m.faces);
        for (f, face) in m.faces.iter().enumerate() {
            if face.iter().any(|&i| i as usize >= n) {
                continue;
            }
            let label = match &m.labels {
                Labels::Uniform(l) => *l,
                Labels::PerFace(l) => l[f],
            };
            if label == BACKGROUND {
                return Err(RenderError::Input(format!(
                    "mesh {m_index}, face {f}: label 0 is the background's"
                )));
            }
            for &i in face {
                out.push(MapVertex {
                    position: m.positions[i as usize],
                    normal: normals[i as usize],
                    label,
                });
            }
        }
    }
    Ok(out)
}

/// A texture with its view, and the buffer it is copied into (rows aligned for the copy).
struct MapTarget {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    readback: wgpu::Buffer,
    row: u32,
    texel: u32,
}

impl MapTarget {
    fn new(
        dev: &wgpu::Device,
        size: wgpu::Extent3d,
        format: wgpu::TextureFormat,
        texel: u32,
    ) -> Self {
        let texture = dev.create_texture(&wgpu::TextureDescriptor {
            label: Some("map"),
            size,
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let row = (texel * size.width).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = dev.create_buffer(&wgpu::BufferDescriptor {
            label: Some("map readback"),
            size: row as u64 * size.height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Self {
            texture,
            view,
            readback,
            row,
            texel,
        }
    }

    fn attachment(&self) -> Option<wgpu::RenderPassColorAttachment<'_>> {
        Some(wgpu::RenderPassColorAttachment {
            view: &self.view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                store: wgpu::StoreOp::Store,
            },
        })
    }

    fn copy(&self, enc: &mut wgpu::CommandEncoder, size: wgpu::Extent3d) {
        enc.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.row),
                    rows_per_image: Some(size.height),
                },
            },
            size,
        );
    }

    /// The texels' bytes, rows packed, once the submitted copy is done.
    fn read(&self, dev: &wgpu::Device, size: wgpu::Extent3d) -> Result<Vec<u8>, RenderError> {
        let packed = (self.texel * size.width) as usize;
        read_rows(dev, &self.readback, self.row, packed, size.height as usize)
    }
}

impl Renderer {
    /// The depth, normal and label maps of `meshes` through `camera`, `width`×`height`.
    pub fn render_maps(
        &self,
        meshes: &[LabelledMesh],
        camera: &Camera,
        width: u32,
        height: u32,
    ) -> Result<Maps, RenderError> {
        self.check_size(width, height)?;
        let vertices = map_vertices(meshes)?;
        let dev = &self.device;
        let columns = |rows: [[f64; 4]; 4]| -> [[f32; 4]; 4] {
            std::array::from_fn(|c| std::array::from_fn(|r| rows[r][c] as f32))
        };
        let uniform = MapSceneUniform {
            view_proj: camera.view_proj(width as f32 / height as f32),
            view: columns(camera.conventions(width, height).view),
        };
        let bind = uniform_bind_group(
            dev,
            &self.maps.layout,
            "maps scene",
            bytemuck::bytes_of(&uniform),
        );
        let size = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        let geometry = MapTarget::new(dev, size, GEOMETRY_FORMAT, 16);
        let labels = MapTarget::new(dev, size, LABEL_FORMAT, 4);
        let depth_view = dev
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("maps depth"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: DEPTH_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&Default::default());
        let vbuf = (!vertices.is_empty()).then(|| {
            dev.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("map vertices"),
                contents: bytemuck::cast_slice(&vertices),
                usage: wgpu::BufferUsages::VERTEX,
            })
        });
        let mut enc = dev.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("maps"),
                color_attachments: &[geometry.attachment(), labels.attachment()],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if let Some(vbuf) = &vbuf {
                pass.set_pipeline(&self.maps.pipeline);
                pass.set_bind_group(0, &bind, &[]);
                pass.set_vertex_buffer(0, vbuf.slice(..));
                pass.draw(0..vertices.len() as u32, 0..1);
            }
        }
        geometry.copy(&mut enc, size);
        labels.copy(&mut enc, size);
        self.queue.submit([enc.finish()]);
        // the readbacks are bytes (no alignment for f32 or u32): native order, as the device's
        let word = |b: &[u8]| [b[0], b[1], b[2], b[3]];
        let g: Vec<f32> = geometry
            .read(dev, size)?
            .chunks_exact(4)
            .map(|b| f32::from_ne_bytes(word(b)))
            .collect();
        let labels: Vec<u32> = labels
            .read(dev, size)?
            .chunks_exact(4)
            .map(|b| u32::from_ne_bytes(word(b)))
            .collect();
        let mut depth_m = Vec::with_capacity(labels.len());
        let mut normals = Vec::with_capacity(labels.len());
        for (texel, &label) in g.chunks_exact(4).zip(&labels) {
            if label == BACKGROUND {
                depth_m.push(0.0);
                normals.push([0.0; 3]);
            } else {
                depth_m.push(texel[0]);
                normals.push([texel[1], texel[2], texel[3]]);
            }
        }
        Ok(Maps {
            width,
            height,
            depth_m,
            normals,
            labels,
        })
    }
}
