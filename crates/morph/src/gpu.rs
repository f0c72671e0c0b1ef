//! wgpu plumbing: a headless [`Context`] and the sparse compute blender [`GpuBlender`].

use crate::blend::{self, BlendedMesh, GpuVertex};
use crate::error::{Error, Result};
use crate::face::Face;
use crate::render::{self, DrawList, Geometry};
use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

/// A device and queue of our own, for tools and tests (games pass their own to the blender).
#[derive(Debug, Clone)]
pub struct Context {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

impl Context {
    /// Opens a device without a window. Backends come from `WGPU_BACKEND` (e.g. `vulkan`), by
    /// default Vulkan and GL; with no adapter the error says how to install lavapipe.
    ///
    /// Without `WGPU_BACKEND`, Vulkan is tried first and GL only when Vulkan has no adapter:
    /// starting wgpu's GL backend probes for a Wayland display, and on a headless machine
    /// libwayland prints `error: XDG_RUNTIME_DIR is invalid or not set` for it.
    pub fn headless() -> Result<Self> {
        let request = |backends: wgpu::Backends| {
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
            desc.backends = backends;
            let instance = wgpu::Instance::new(desc);
            pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                force_fallback_adapter: false,
                compatible_surface: None,
                apply_limit_buckets: false,
            }))
            .map(|a| (instance, a))
        };
        let (instance, adapter) = match wgpu::Backends::from_env() {
            Some(b) => request(b),
            None => request(wgpu::Backends::VULKAN).or_else(|_| request(wgpu::Backends::GL)),
        }
        .map_err(|e| Error::NoAdapter(e.to_string()))?;
        let alimits = adapter.limits();
        let mut limits = wgpu::Limits::downlevel_defaults();
        // Storage-buffer morphing needs more than the WebGL2-level defaults; take what the adapter has.
        limits.max_storage_buffer_binding_size = alimits.max_storage_buffer_binding_size;
        limits.max_buffer_size = alimits.max_buffer_size;
        limits.max_storage_buffers_per_shader_stage =
            alimits.max_storage_buffers_per_shader_stage.min(16);
        limits.max_compute_workgroups_per_dimension = alimits.max_compute_workgroups_per_dimension;
        limits.max_texture_dimension_2d = alimits.max_texture_dimension_2d;
        let (device, queue) =
            pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
                label: Some("kuchipaku"),
                required_features: wgpu::Features::empty(),
                required_limits: limits,
                experimental_features: wgpu::ExperimentalFeatures::disabled(),
                memory_hints: wgpu::MemoryHints::Performance,
                trace: wgpu::Trace::Off,
            }))?;
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
        })
    }

    /// `name (backend, device type)` of the adapter.
    pub fn describe(&self) -> String {
        let i = self.adapter.get_info();
        format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
    }
}

/// Blocks until the queue is idle.
pub(crate) fn wait(device: &wgpu::Device) -> Result<()> {
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map(|_| ())
        .map_err(Error::from)
}

/// Reads `n_vertices` blended vertices back from a GPU vertex buffer (tests and tools).
pub(crate) fn read_vertices(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    src: &wgpu::Buffer,
    n_vertices: u32,
) -> Result<BlendedMesh> {
    let size = u64::from(n_vertices) * std::mem::size_of::<GpuVertex>() as u64;
    let bytes = read_buffer(device, queue, src, size)?;
    let verts: &[GpuVertex] =
        bytemuck::try_cast_slice(&bytes).map_err(|_| Error::ReadbackSize {
            what: "vertices",
            bytes: bytes.len(),
        })?;
    Ok(BlendedMesh::from_gpu_vertices(verts))
}

/// Copies a buffer back to the CPU (test and tool path, not per frame in a game).
pub(crate) fn read_buffer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    src: &wgpu::Buffer,
    size: u64,
) -> Result<Vec<u8>> {
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("kuchipaku readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    enc.copy_buffer_to_buffer(src, 0, &staging, 0, size);
    queue.submit([enc.finish()]);
    let slice = staging.slice(..);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    wait(device)?;
    rx.recv().map_err(|_| Error::ReadbackLost)??;
    let data = slice.get_mapped_range()?.to_vec();
    staging.unmap();
    Ok(data)
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Params {
    n_vertices: u32,
    n_ranges: u32,
    total: u32,
    row_threads: u32,
    pos_scale: f32,
    nrm_scale: f32,
    pos_inv: f32,
    nrm_inv: f32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Range {
    first: u32,
    count: u32,
    start: u32,
    weight: f32,
}

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Delta {
    d: [f32; 3],
    vertex: u32,
    n: [f32; 3],
    pad: u32,
}

pub(crate) const WORKGROUP: u32 = 64;

/// Workgroup counts `(x, y)` covering `threads` invocations, and the invocations per row.
pub(crate) fn dispatch_size(threads: u32, max_dim: u32) -> (u32, u32, u32) {
    let groups = threads.div_ceil(WORKGROUP).max(1);
    let x = groups.min(max_dim.max(1));
    let y = groups.div_ceil(x);
    (x, y, x * WORKGROUP)
}

/// WGSL source of the blend kernels.
pub const BLEND_WGSL: &str = include_str!("blend.wgsl");

/// The sparse GPU blender: per frame, only the active targets' deltas are dispatched.
///
/// [`GpuBlender::vertex_buffer`] holds the result ([`GpuVertex`] layout, `VERTEX | STORAGE`),
/// ready to draw with [`GpuBlender::index_buffer`].
pub struct GpuBlender {
    device: wgpu::Device,
    queue: wgpu::Queue,
    face: Face,
    /// Per target: offset of its first delta in `deltas`.
    target_first: Vec<u32>,
    params: wgpu::Buffer,
    resolve_params: wgpu::Buffer,
    ranges: wgpu::Buffer,
    out: wgpu::Buffer,
    index: wgpu::Buffer,
    draws: DrawList,
    accumulate: wgpu::ComputePipeline,
    resolve: wgpu::ComputePipeline,
    accumulate_bg: wgpu::BindGroup,
    resolve_bg: wgpu::BindGroup,
    last_weights: Option<Vec<f32>>,
    n_vertices: u32,
    max_dim: u32,
    last_active_deltas: u64,
    last_touched: u64,
    touched: wgpu::Buffer,
    mark: Vec<u32>,
    stamp: u32,
    prev_touched: Vec<u32>,
    full_resolve: bool,
}

impl GpuBlender {
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, face: &Face) -> Result<Self> {
        Self::build(device, queue, face, None)
    }

    /// Like [`GpuBlender::new`], but blends into the caller's own vertex buffer (a game's), which
    /// needs `STORAGE | COPY_DST` usage and at least `vertex_count × 32` bytes; the vertices are
    /// written at its start in the [`GpuVertex`] layout.
    pub fn with_output_buffer(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        face: &Face,
        output: wgpu::Buffer,
    ) -> Result<Self> {
        Self::build(device, queue, face, Some(output))
    }

    fn build(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        face: &Face,
        output: Option<wgpu::Buffer>,
    ) -> Result<Self> {
        let n_vertices = face.vertex_count();
        if n_vertices == 0 {
            return Err(Error::invalid(&face.path, "the face has no vertices"));
        }
        let mut deltas = Vec::with_capacity(face.delta_count());
        let mut target_first = Vec::with_capacity(face.targets.len());
        for t in &face.targets {
            target_first.push(deltas.len() as u32);
            let d = &t.deltas;
            for i in 0..d.len() {
                deltas.push(Delta {
                    d: d.positions[i],
                    vertex: d.vertices[i],
                    n: d.normals[i],
                    pad: 0,
                });
            }
        }
        if deltas.is_empty() {
            // Bindings must not be empty; one inert delta is never dispatched.
            deltas.push(Delta::zeroed());
        }
        let limits = device.limits();
        let delta_bytes = (deltas.len() * std::mem::size_of::<Delta>()) as u64;
        let acc_bytes = n_vertices as u64 * 24;
        let out_bytes = n_vertices as u64 * 32;
        let max_binding = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        for (what, b) in [
            ("deltas", delta_bytes),
            ("accumulators", acc_bytes),
            ("vertices", out_bytes),
        ] {
            if b > max_binding {
                return Err(Error::BindingTooLarge {
                    what: format!("{}: {what}", face.path.display()),
                    need: b,
                    max: max_binding,
                });
            }
        }
        let base: Vec<GpuVertex> = face
            .base_positions()
            .into_iter()
            .zip(face.base_normals())
            .map(|(p, n)| GpuVertex::new(p, n))
            .collect();
        let storage = wgpu::BufferUsages::STORAGE;
        let deltas_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("kuchipaku deltas"),
            contents: bytemuck::cast_slice(&deltas),
            usage: storage,
        });
        let base_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("kuchipaku base vertices"),
            contents: bytemuck::cast_slice(&base),
            usage: storage,
        });
        let out = match output {
            Some(b) => {
                let need = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
                if !b.usage().contains(need) || b.size() < out_bytes {
                    return Err(Error::OutputBuffer {
                        need: out_bytes,
                        have: b.size(),
                        usage: format!("{:?}", b.usage()),
                    });
                }
                queue.write_buffer(&b, 0, bytemuck::cast_slice(&base));
                b
            }
            None => device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("kuchipaku blended vertices"),
                contents: bytemuck::cast_slice(&base),
                usage: storage
                    | wgpu::BufferUsages::VERTEX
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
            }),
        };
        let acc = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("kuchipaku accumulators"),
            size: acc_bytes,
            usage: storage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let touched = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("kuchipaku touched vertices"),
            size: n_vertices as u64 * 4,
            usage: storage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let ranges = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("kuchipaku active ranges"),
            size: (face.targets.len().max(1) * std::mem::size_of::<Range>()) as u64,
            usage: storage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let uniform = |label| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: std::mem::size_of::<Params>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        // One uniform per pass: their dispatch row widths differ.
        let params = uniform("kuchipaku accumulate params");
        let resolve_params = uniform("kuchipaku resolve params");
        let index = render::index_buffer(device, face, wgpu::BufferUsages::INDEX);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("kuchipaku blend.wgsl"),
            source: wgpu::ShaderSource::Wgsl(BLEND_WGSL.into()),
        });
        let pipeline = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: None,
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let accumulate = pipeline("accumulate");
        let resolve = pipeline("resolve");
        fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: buffer.as_entire_binding(),
            }
        }
        let accumulate_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("kuchipaku accumulate"),
            layout: &accumulate.get_bind_group_layout(0),
            entries: &[
                entry(0, &params),
                entry(1, &ranges),
                entry(2, &deltas_buf),
                entry(3, &acc),
            ],
        });
        let resolve_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("kuchipaku resolve"),
            layout: &resolve.get_bind_group_layout(0),
            entries: &[
                entry(0, &resolve_params),
                entry(4, &base_buf),
                entry(5, &out),
                entry(6, &acc),
                entry(7, &touched),
            ],
        });
        Ok(Self {
            device: device.clone(),
            queue: queue.clone(),
            face: face.clone(),
            target_first,
            params,
            resolve_params,
            ranges,
            out,
            index,
            draws: DrawList::from_face(face),
            accumulate,
            resolve,
            accumulate_bg,
            resolve_bg,
            last_weights: None,
            n_vertices: n_vertices as u32,
            max_dim: limits.max_compute_workgroups_per_dimension,
            last_active_deltas: 0,
            last_touched: 0,
            touched,
            mark: vec![0; n_vertices],
            stamp: 0,
            prev_touched: Vec::new(),
            full_resolve: false,
        })
    }

    /// Records the blend for `weights` into `encoder` (the caller submits). Unchanged weights
    /// record nothing. Errors (wrong length, non-finite weights) leave the GPU untouched.
    pub fn encode(&mut self, encoder: &mut wgpu::CommandEncoder, weights: &[f32]) -> Result<bool> {
        self.face.check_weights(weights)?;
        if self.last_weights.as_deref() == Some(weights) {
            return Ok(false);
        }
        let active = blend::active_targets(weights);
        let (sp, sn) = blend::fixed_scales(&self.face, &active);
        let mut ranges = Vec::with_capacity(active.len().max(1));
        let mut total = 0u32;
        for &(k, w) in &active {
            let count = self.face.targets[k].deltas.len() as u32;
            if count == 0 {
                continue;
            }
            ranges.push(Range {
                first: self.target_first[k],
                count,
                start: total,
                weight: w,
            });
            total += count;
        }
        let n_ranges = ranges.len() as u32;
        if ranges.is_empty() {
            ranges.push(Range::zeroed());
        }
        // Vertices to resolve: those the active targets move, plus those moved last frame (now
        // back to base). Everything else already holds its base value in the output buffer.
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.mark.iter_mut().for_each(|m| *m = 0);
            self.stamp = 1;
        }
        let mut touched: Vec<u32> = Vec::new();
        for &(k, _) in &active {
            for &v in &self.face.targets[k].deltas.vertices {
                let m = &mut self.mark[v as usize];
                if *m != self.stamp {
                    *m = self.stamp;
                    touched.push(v);
                }
            }
        }
        let moved_now = touched.len();
        if self.full_resolve {
            touched = (0..self.n_vertices).collect();
            self.full_resolve = false;
        } else {
            for &v in &self.prev_touched {
                let m = &mut self.mark[v as usize];
                if *m != self.stamp {
                    *m = self.stamp;
                    touched.push(v);
                }
            }
        }
        let n_touched = touched.len() as u32;
        let (ax, ay, arow) = dispatch_size(total, self.max_dim);
        let (rx, ry, rrow) = dispatch_size(n_touched, self.max_dim);
        let params = |count, row_threads| Params {
            n_vertices: count,
            n_ranges,
            total,
            row_threads,
            pos_scale: sp,
            nrm_scale: sn,
            pos_inv: 1.0 / sp,
            nrm_inv: 1.0 / sn,
        };
        self.queue
            .write_buffer(&self.ranges, 0, bytemuck::cast_slice(&ranges));
        if total > 0 {
            self.queue.write_buffer(
                &self.params,
                0,
                bytemuck::bytes_of(&params(self.n_vertices, arow)),
            );
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("kuchipaku accumulate"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.accumulate);
            pass.set_bind_group(0, &self.accumulate_bg, &[]);
            pass.dispatch_workgroups(ax, ay, 1);
        }
        if n_touched > 0 {
            self.queue
                .write_buffer(&self.touched, 0, bytemuck::cast_slice(&touched));
            self.queue.write_buffer(
                &self.resolve_params,
                0,
                bytemuck::bytes_of(&params(n_touched, rrow)),
            );
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("kuchipaku resolve"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.resolve);
            pass.set_bind_group(0, &self.resolve_bg, &[]);
            pass.dispatch_workgroups(rx, ry, 1);
        }
        touched.truncate(moved_now);
        self.prev_touched = touched;
        self.last_touched = u64::from(n_touched);
        self.last_active_deltas = u64::from(total);
        self.last_weights = Some(weights.to_vec());
        Ok(true)
    }

    /// Forgets the last weights, so the next blend runs even if they are unchanged.
    /// Also resolves every vertex on the next blend: call it after anything else wrote the
    /// output buffer (e.g. control-point offsets).
    pub fn invalidate(&mut self) {
        self.last_weights = None;
        self.full_resolve = true;
    }

    /// Blends and submits. The result is in [`GpuBlender::vertex_buffer`] once the queue runs.
    pub fn blend(&mut self, weights: &[f32]) -> Result<()> {
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("kuchipaku blend"),
            });
        if self.encode(&mut enc, weights)? {
            self.queue.submit([enc.finish()]);
        }
        Ok(())
    }

    /// Reads the current blended vertices back (tests and tools).
    pub fn read_back(&self) -> Result<BlendedMesh> {
        read_vertices(&self.device, &self.queue, &self.out, self.n_vertices)
    }

    /// Waits until submitted blends have finished (for timing).
    pub fn wait(&self) -> Result<()> {
        wait(&self.device)
    }

    /// Deformed vertices, [`GpuVertex`] layout (stride 32: position at 0, normal at 16).
    pub fn vertex_buffer(&self) -> &wgpu::Buffer {
        &self.out
    }

    /// Triangle indices (u32) of all primitives, local to each primitive: draw primitive `p`
    /// with `base_vertex = face.primitives[p].first_vertex`.
    pub fn index_buffer(&self) -> &wgpu::Buffer {
        &self.index
    }

    pub fn face(&self) -> &Face {
        &self.face
    }

    /// What the renderer draws: [`GpuBlender::vertex_buffer`], [`GpuBlender::index_buffer`]
    /// and one draw per primitive.
    pub fn geometry(&self) -> Geometry<'_> {
        Geometry {
            vertices: &self.out,
            indices: &self.index,
            draws: &self.draws,
        }
    }

    /// Deltas dispatched by the last blend.
    pub fn last_active_deltas(&self) -> u64 {
        self.last_active_deltas
    }

    /// Bytes the last blend read and wrote on the GPU (deltas, atomics, base and output).
    pub fn last_bytes_moved(&self) -> u64 {
        // Per delta: 32 B read + 6 atomic read-modify-writes of 4 B. Per resolved vertex: its
        // index, 24 B of accumulators read and zeroed, 32 B base read, 32 B written.
        self.last_active_deltas * (32 + 48) + self.last_touched * (4 + 24 + 24 + 32 + 32)
    }

    /// The vertex buffer layout matching [`GpuVertex`].
    pub fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
        const ATTRS: [wgpu::VertexAttribute; 2] = [
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x3,
                offset: 0,
                shader_location: 0,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x3,
                offset: 16,
                shader_location: 1,
            },
        ];
        wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<GpuVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &ATTRS,
        }
    }
}
