//! The GPU backend: the same substep as the CPU backend, as WGSL compute shaders
//! (shaders/xpbd.wgsl) run through wgpu on any Vulkan, Metal or DX12 device (or Mesa's
//! lavapipe on a machine without a GPU). Body contacts and self contacts are found once per
//! frame on the CPU (the BVH queries) and uploaded; the GPU resolves them every substep;
//! positions and velocities come back once per frame for the static test and the next search.

use wgpu::util::DeviceExt;

use crate::solver::{FrameStats, Outcome, Solver};
use crate::vec::*;

/// The WGSL source, compiled into the binary.
pub const SHADER: &str = include_str!("../../../shaders/xpbd.wgsl");

/// Why the GPU backend cannot run.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// wgpu found no adapter.
    #[error("no GPU adapter (Vulkan, Metal or DX12): {0}")]
    NoAdapter(String),
    /// The adapter gave no device.
    #[error("GPU device: {0}")]
    Device(String),
}

/// Defines `Params` and `PARAMS_LAYOUT`, each field's name, offset and size (bytes), which a
/// test compares with xpbd.wgsl's `Params` as naga lays it out.
macro_rules! gpu_params {
    ($($(#[$doc:meta])* $field:ident: $ty:ty,)*) => {
        /// The uniform of xpbd.wgsl (`struct Params` there, field for field).
        #[repr(C)]
        #[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
        struct Params {
            $($(#[$doc])* $field: $ty,)*
        }

        #[cfg(test)]
        const PARAMS_LAYOUT: &[(&str, usize, usize)] = &[
            $((stringify!($field), std::mem::offset_of!(Params, $field), std::mem::size_of::<$ty>()),)*
        ];
    };
}

gpu_params! {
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
    /// Where the self-contact records start in `selfc` (after the n + 1 offsets).
    self_offset: u32,
    /// 1: self contacts with the other corrections, before the speed limit (GarmentCodeData's
    /// way, for garments that start tangled); 0: after them
    self_first: u32,
    /// Every velocity's factor for the linear damping (1: none).
    linear_factor: f32,
    /// A uniform's size is a multiple of 16 bytes.
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

/// A drape on the GPU. `host` keeps the CPU-side mirror: its positions after every frame, its
/// BVH contacts and its residuals.
pub struct GpuSolver<'a> {
    /// The CPU-side mirror of the drape (positions after every frame, contacts, residuals).
    pub host: Solver<'a>,
    /// The adapter's name (drapes.parquet's backend is "gpu: " and this).
    pub adapter: String,
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipelines: Kernels,
    bind_group: wgpu::BindGroup,
    params: wgpu::Buffer,
    state: wgpu::Buffer,
    aux: wgpu::Buffer,
    staging: wgpu::Buffer,
    /// The self contacts of the frame (offsets, records), grown as needed; the bind group's
    /// layout and its other buffers, to rebind it when it grows.
    selfc: wgpu::Buffer,
    layout: wgpu::BindGroupLayout,
    bound: Vec<wgpu::Buffer>,
    attach_offset: u32,
    slots_offset: u32,
    attach_start_offset: u32,
}

/// The compute pipelines of xpbd.wgsl; springs and bends: [first iteration, later ones].
struct Kernels {
    integrate: wgpu::ComputePipeline,
    springs: [wgpu::ComputePipeline; 2],
    bends: [wgpu::ComputePipeline; 2],
    apply: wgpu::ComputePipeline,
    gather: wgpu::ComputePipeline,
    self_contacts: wgpu::ComputePipeline,
    self_apply: [wgpu::ComputePipeline; 2],
}

impl Kernels {
    /// Every entry point of xpbd.wgsl as a pipeline on `layout`.
    fn new(device: &wgpu::Device, layout: &wgpu::BindGroupLayout) -> Kernels {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("xpbd.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("xpbd"),
            bind_group_layouts: &[Some(layout)],
            immediate_size: 0,
        });
        let pipeline = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        Kernels {
            integrate: pipeline("integrate"),
            springs: [pipeline("springs_first"), pipeline("springs_more")],
            bends: [pipeline("bends_first"), pipeline("bends_more")],
            apply: pipeline("apply"),
            gather: pipeline("gather"),
            self_contacts: pipeline("self_contacts"),
            self_apply: [pipeline("self_apply"), pipeline("self_apply_last")],
        }
    }
}

/// A device on the most capable adapter (Vulkan, Metal or DX12; `WGPU_BACKEND` overrides), and
/// the adapter's name; with `allow_software` false a CPU adapter counts as none.
fn open_device(allow_software: bool) -> Result<(wgpu::Device, wgpu::Queue, String), GpuError> {
    // no GL, whose probing only makes noise
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
    let instance = wgpu::Instance::new(desc);
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        force_fallback_adapter: false,
        compatible_surface: None,
        ..Default::default()
    }))
    .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
    let info = adapter.get_info();
    if !allow_software && info.device_type == wgpu::DeviceType::Cpu {
        return Err(GpuError::NoAdapter(format!(
            "only the software adapter {} ({:?})",
            info.name, info.backend
        )));
    }
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("garmentgen xpbd"),
        required_limits: adapter.limits(),
        ..Default::default()
    }))
    .map_err(|e| GpuError::Device(e.to_string()))?;
    Ok((device, queue, format!("{} ({:?})", info.name, info.backend)))
}

/// The bindings of xpbd.wgsl: 0 the uniform, 1-9 the storage buffers (read-write where the
/// kernels write them).
fn bind_group_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let entry = |binding: u32, ty: wgpu::BufferBindingType| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    let ro = wgpu::BufferBindingType::Storage { read_only: true };
    let rw = wgpu::BufferBindingType::Storage { read_only: false };
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("xpbd"),
        entries: &[
            entry(0, wgpu::BufferBindingType::Uniform),
            entry(1, rw),
            entry(2, ro),
            entry(3, ro),
            entry(4, rw),
            entry(5, ro),
            entry(6, ro),
            entry(7, rw),
            entry(8, ro),
            entry(9, rw),
        ],
    })
}

/// The scene in the flat arrays the kernels read (the layouts at the top of xpbd.wgsl).
struct PackedScene {
    /// Positions, velocities, 6 words of scratch and the inverse mass, per particle.
    state: Vec<f32>,
    /// Springs (i, j), then bends (four particles each).
    topo: Vec<u32>,
    /// Rest lengths of the springs.
    rest: Vec<f32>,
    /// Per particle its constraint slots (start offsets, then slots), then its attachments'
    /// start offsets.
    csr: Vec<u32>,
    /// Contacts (7 words per particle), then attachments (8 words each).
    aux: Vec<f32>,
    total_slots: usize,
    slots_offset: u32,
    attach_start_offset: u32,
    attach_offset: u32,
}

impl PackedScene {
    fn of(host: &Solver) -> PackedScene {
        let n = host.x.len();
        let flat = |v: &[V3]| -> Vec<f32> { v.iter().flat_map(|p| p.iter().copied()).collect() };
        let mut state = flat(&host.x);
        state.extend(flat(&host.v));
        state.extend(vec![0.0f32; 6 * n]);
        state.extend(host.w.iter().copied());
        let mut topo: Vec<u32> = host.springs.iter().flat_map(|s| [s.0, s.1]).collect();
        topo.extend(host.bends.iter().flatten());
        let rest: Vec<f32> = host.springs.iter().map(|s| s.2).collect();
        let (slot_start, slots) = constraint_slots(n, &host.springs, &host.bends);
        let total_slots = slots.len();
        let mut csr: Vec<u32> = slot_start;
        let slots_offset = csr.len() as u32;
        csr.extend(slots);
        let attach_start_offset = csr.len() as u32;
        let mut attach: Vec<f32> = Vec::new();
        let mut count = 0u32;
        csr.push(0);
        for list in &host.attached {
            for &a in list {
                let a = &host.attachments[a as usize];
                attach.extend_from_slice(&[
                    a.point[0],
                    a.point[1],
                    a.point[2],
                    a.normal[0],
                    a.normal[1],
                    a.normal[2],
                    a.ke,
                    a.kd,
                ]);
                count += 1;
            }
            csr.push(count);
        }
        let attach_offset = (7 * n) as u32;
        let mut aux = vec![0.0f32; 7 * n];
        aux.extend(attach);
        PackedScene {
            state,
            topo,
            rest,
            csr,
            aux,
            total_slots,
            slots_offset,
            attach_start_offset,
            attach_offset,
        }
    }
}

impl<'a> GpuSolver<'a> {
    /// Sets up the device and uploads the scene prepared by `host`; any adapter will do,
    /// software ones (Mesa's lavapipe) included.
    pub fn new(host: Solver<'a>) -> Result<Self, GpuError> {
        Self::with_adapter_choice(host, true)
    }

    /// As [`GpuSolver::new`]; with `allow_software` false an adapter that runs on the CPU
    /// counts as none (the CPU backend is faster than a CPU pretending to be a GPU).
    pub fn with_adapter_choice(host: Solver<'a>, allow_software: bool) -> Result<Self, GpuError> {
        let (device, queue, adapter) = open_device(allow_software)?;
        let n = host.x.len();
        let packed = PackedScene::of(&host);
        let storage = |label: &str, bytes: &[u8], extra: wgpu::BufferUsages| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: if bytes.is_empty() { &[0u8; 16] } else { bytes },
                usage: wgpu::BufferUsages::STORAGE | extra,
            })
        };
        let copy = wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
        let none = wgpu::BufferUsages::empty();
        let state = storage("state", bytemuck::cast_slice(&packed.state), copy);
        let aux = storage(
            "aux",
            bytemuck::cast_slice(&packed.aux),
            wgpu::BufferUsages::COPY_DST,
        );
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("params"),
            size: std::mem::size_of::<Params>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("staging"),
            size: (6 * n * 4) as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let zeros = |len: usize| vec![0.0f32; len];
        // in the order of the bind group layout's bindings 0-7 and 9 (8 is `selfc`)
        let bound = vec![
            params.clone(),
            state.clone(),
            storage("topo", bytemuck::cast_slice(&packed.topo), none),
            storage("rest", bytemuck::cast_slice(&packed.rest), none),
            storage(
                "deltas",
                bytemuck::cast_slice(&zeros(3 * packed.total_slots.max(1))),
                none,
            ),
            storage("csr", bytemuck::cast_slice(&packed.csr), none),
            aux.clone(),
            storage(
                "lambda",
                bytemuck::cast_slice(&zeros((host.springs.len() + host.bends.len()).max(1))),
                none,
            ),
            storage("selfd", bytemuck::cast_slice(&zeros(3 * n.max(1))), none),
        ];
        let layout = bind_group_layout(&device);
        let selfc = self_buffer(&device, 4 * (n + 1) + 32 * 1024);
        let bind_group = bind(&device, &layout, &bound, &selfc);
        let pipelines = Kernels::new(&device, &layout);
        Ok(Self {
            adapter,
            host,
            device,
            queue,
            pipelines,
            bind_group,
            params,
            state,
            aux,
            staging,
            selfc,
            layout,
            bound,
            attach_offset: packed.attach_offset,
            slots_offset: packed.slots_offset,
            attach_start_offset: packed.attach_start_offset,
        })
    }

    /// One frame: contacts on the CPU, `substeps` substeps on the GPU, positions back.
    pub fn step_frame(&mut self) -> FrameStats {
        let h = &mut self.host;
        let (searched, contact_search_s) = h.collide();
        let (self_search_s, self_searched) = h.collide_self();
        // the self contacts: offsets, then the records, as words
        let sc = &h.self_contacts;
        let mut words: Vec<u32> = sc.offsets.clone();
        words.resize(h.x.len() + 1, *sc.offsets.last().unwrap_or(&0));
        let self_offset = words.len() as u32;
        words.extend_from_slice(bytemuck::cast_slice(&sc.records));
        let bytes = (4 * words.len()) as u64;
        if bytes > self.selfc.size() {
            self.selfc = self_buffer(&self.device, (2 * bytes) as usize);
            self.bind_group = bind(&self.device, &self.layout, &self.bound, &self.selfc);
        }
        self.queue
            .write_buffer(&self.selfc, 0, bytemuck::cast_slice(&words));
        let h = &mut self.host;
        let start = h.x.clone();
        let p = h.params.clone();
        let n = h.x.len();
        let dt = 1.0 / (p.fps * p.substeps as f32);
        let gravity = if h.frame < p.zero_gravity_frames {
            0.0
        } else {
            p.gravity
        };
        let attach = h.attachments_hold();
        let params = Params {
            n: n as u32,
            n_springs: h.springs.len() as u32,
            n_bends: h.bends.len() as u32,
            attach_on: attach as u32,
            dt,
            gravity,
            damping: p.damping,
            damping_velocity: p.damping_velocity,
            max_velocity_cm_s: p.max_velocity_cm_s,
            spring_alpha: 1.0 / (p.spring_ke * dt * dt),
            spring_gamma: p.spring_kd / (p.spring_ke * dt),
            bend_alpha: 1.0 / (p.bend_ke * dt * dt),
            bend_gamma: p.bend_kd / (p.bend_ke * dt),
            bend_on: (p.bend_ke > 0.0 && p.bend_kd >= 0.0) as u32,
            friction: p.friction,
            radius: p.particle_radius,
            relax: p.contact_relax,
            slots_offset: self.slots_offset,
            attach_start_offset: self.attach_start_offset,
            attach_offset: self.attach_offset,
            thickness: p.body_thickness,
            self_thickness: p.self_thickness,
            self_offset,
            self_first: h.tangled_start() as u32,
            linear_factor: p.linear_damping_factor(dt),
            pad0: 0,
            pad1: 0,
            pad2: 0,
        };
        self.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let contacts: Vec<f32> = h
            .contacts
            .iter()
            .flat_map(|c| match c {
                Some((b, nn)) => [b[0], b[1], b[2], nn[0], nn[1], nn[2], 1.0],
                None => [0.0; 7],
            })
            .collect();
        self.queue
            .write_buffer(&self.aux, 0, bytemuck::cast_slice(&contacts));
        let groups = |count: usize| (count as u32).div_ceil(64).max(1);
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("frame"),
            });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("substeps"),
                timestamp_writes: None,
            });
            pass.set_bind_group(0, &self.bind_group, &[]);
            let k = &self.pipelines;
            let iterations = p.iterations.max(1) as usize;
            let first = h.tangled_start();
            for _ in 0..p.substeps {
                let mut run = |kernel: &wgpu::ComputePipeline, count: usize| {
                    pass.set_pipeline(kernel);
                    pass.dispatch_workgroups(groups(count), 1, 1);
                };
                run(&k.integrate, n);
                for it in 0..iterations {
                    let more = (it > 0) as usize;
                    let last = it + 1 == iterations;
                    run(&k.springs[more], h.springs.len());
                    run(&k.bends[more], h.bends.len());
                    // always: it also clears the corrections of a frame without self contacts
                    if first {
                        run(&k.self_contacts, n);
                    }
                    run(if last { &k.gather } else { &k.apply }, n);
                    if !first {
                        run(&k.self_contacts, n);
                    }
                    run(&k.self_apply[last as usize], n);
                }
            }
        }
        // positions and velocities (the next frame's searches predict with them)
        enc.copy_buffer_to_buffer(&self.state, 0, &self.staging, 0, (6 * n * 4) as u64);
        self.queue.submit([enc.finish()]);
        let slice = self.staging.slice(..);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
        {
            let data = slice.get_mapped_range().expect("mapped staging buffer");
            let xs: &[f32] = bytemuck::cast_slice(&data);
            for (i, p) in h.x.iter_mut().enumerate() {
                *p = [xs[3 * i], xs[3 * i + 1], xs[3 * i + 2]];
            }
            let vs = &xs[3 * n..];
            for (i, v) in h.v.iter_mut().enumerate() {
                *v = [vs[3 * i], vs[3 * i + 1], vs[3 * i + 2]];
            }
        }
        self.staging.unmap();
        h.frame += 1;
        let window_moving_fraction = h.observe_rest_window();
        let sc = &h.self_contacts;
        FrameStats {
            searched,
            contact_search_s,
            self_search_s,
            crossing_edges: sc.crossing_edges,
            point_triangle: sc.point_triangle,
            edge_edge: sc.edge_edge,
            dragged: sc.dragged,
            untangling: sc.untangling,
            self_searched,
            window_moving_fraction,
            ..crate::solver::frame_stats(h.frame, &h.x, &start, p.static_threshold, &h.contacts)
        }
    }

    /// As [`Solver::run`].
    pub fn run(&mut self, stop: impl FnMut(&FrameStats) -> bool) -> (Outcome, Vec<FrameStats>) {
        let params = self.host.params.clone();
        let (attached, start) = (!self.host.attachments.is_empty(), self.host.frame);
        crate::solver::drive(&params, attached, start, stop, |release| {
            if release {
                self.host.release_attachments();
            }
            let st = self.step_frame();
            let h = &self.host;
            let finite = h.x.iter().all(|q| q.iter().all(|c| c.is_finite()));
            (st, finite, h.attachments_hold(), h.released_at)
        })
    }
}

/// Per particle, the slots of the correction buffer its springs (2 per spring: i, j) and bends
/// (4 per bend) write, as CSR (start per particle, slot list): the GPU gathers instead of
/// adding atomically.
/// A buffer for the self contacts of `bytes` bytes.
fn self_buffer(device: &wgpu::Device, bytes: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("selfc"),
        size: (bytes.div_ceil(16) * 16) as u64,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// The bind group of the kernels: `bound` (bindings 0 to 7 and 9), the self contacts at 8.
fn bind(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    bound: &[wgpu::Buffer],
    selfc: &wgpu::Buffer,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("xpbd"),
        layout,
        entries: &bound[..8]
            .iter()
            .chain([selfc])
            .chain(&bound[8..])
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect::<Vec<_>>(),
    })
}

fn constraint_slots(
    n: usize,
    springs: &[(u32, u32, f32)],
    bends: &[[u32; 4]],
) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; n + 1];
    for s in springs {
        start[s.0 as usize + 1] += 1;
        start[s.1 as usize + 1] += 1;
    }
    for b in bends {
        for &v in b {
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut slots = vec![0u32; springs.len() * 2 + bends.len() * 4];
    let ends = springs
        .iter()
        .enumerate()
        .flat_map(|(k, s)| [(s.0, 2 * k), (s.1, 2 * k + 1)])
        .chain(
            bends
                .iter()
                .enumerate()
                .flat_map(|(k, b)| (0..4).map(move |e| (b[e], springs.len() * 2 + 4 * k + e))),
        );
    for (v, slot) in ends {
        slots[fill[v as usize] as usize] = slot as u32;
        fill[v as usize] += 1;
    }
    (start, slots)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The uniform is written twice, in Rust and in WGSL: the two must agree field for field
    /// (names, offsets, sizes) and in total size, or the kernels read the wrong values.
    #[test]
    fn the_params_uniform_has_the_shaders_layout() {
        let module = naga::front::wgsl::parse_str(SHADER).expect("xpbd.wgsl parses");
        let (members, span) = module
            .types
            .iter()
            .find_map(|(_, t)| match (&t.name, &t.inner) {
                (Some(name), naga::TypeInner::Struct { members, span }) if name == "Params" => {
                    Some((members.clone(), *span))
                }
                _ => None,
            })
            .expect("xpbd.wgsl has a struct Params");
        let wgsl: Vec<(String, usize, usize)> = members
            .iter()
            .map(|m| {
                let size = module.types[m.ty].inner.size(module.to_ctx()) as usize;
                (m.name.clone().unwrap_or_default(), m.offset as usize, size)
            })
            .collect();
        let rust: Vec<(String, usize, usize)> = PARAMS_LAYOUT
            .iter()
            .map(|(n, o, s)| (n.to_string(), *o, *s))
            .collect();
        assert_eq!(rust, wgsl);
        assert_eq!(std::mem::size_of::<Params>(), span as usize);
        assert_eq!(span % 16, 0, "a uniform's size is a multiple of 16 bytes");
    }
}
