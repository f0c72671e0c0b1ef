//! The dense GPU blend: every target's delta for every vertex, no skipping. It is the baseline
//! the sparse [`crate::GpuBlender`] is benchmarked against, and a fallback for meshes where
//! nearly every vertex moves in every target. Float accumulation, so it matches the sparse path
//! to rounding, not bit for bit.

use crate::blend::{BlendedMesh, GpuVertex};
use crate::error::{Error, Result};
use crate::face::Face;
use crate::gpu::{dispatch_size, read_vertices};
use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt;

/// WGSL source of the dense kernel.
pub const DENSE_WGSL: &str = include_str!("dense.wgsl");

#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct Params {
    n_vertices: u32,
    first_target: u32,
    n_targets: u32,
    row_threads: u32,
    flags: u32,
    pad: [u32; 3],
}

struct Chunk {
    bind_group: wgpu::BindGroup,
}

pub struct DenseGpuBlender {
    device: wgpu::Device,
    queue: wgpu::Queue,
    n_targets: usize,
    n_vertices: u32,
    weights: wgpu::Buffer,
    out: wgpu::Buffer,
    pipeline: wgpu::ComputePipeline,
    chunks: Vec<Chunk>,
    groups: (u32, u32),
}

impl DenseGpuBlender {
    /// Expands the face's sparse targets into dense per-vertex arrays, split into buffers the
    /// device can bind.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, face: &Face) -> Result<Self> {
        let nv = face.vertex_count();
        let nt = face.targets.len();
        if nv == 0 || nt == 0 {
            return Err(Error::invalid(
                &face.path,
                "dense blend needs vertices and targets",
            ));
        }
        let limits = device.limits();
        let per_target = nv as u64 * 32;
        let max_binding = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let per_chunk = (max_binding / per_target) as usize;
        if per_chunk == 0 {
            return Err(Error::BindingTooLarge {
                what: format!("{nv} vertices of one target"),
                need: per_target,
                max: max_binding,
            });
        }
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("kuchipaku dense.wgsl"),
            source: wgpu::ShaderSource::Wgsl(DENSE_WGSL.into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("kuchipaku dense"),
            layout: None,
            module: &module,
            entry_point: Some("blend_dense"),
            compilation_options: Default::default(),
            cache: None,
        });
        let base: Vec<GpuVertex> = face
            .base_positions()
            .into_iter()
            .zip(face.base_normals())
            .map(|(p, n)| GpuVertex::new(p, n))
            .collect();
        let base_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("kuchipaku dense base"),
            contents: bytemuck::cast_slice(&base),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let out = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("kuchipaku dense out"),
            contents: bytemuck::cast_slice(&base),
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::VERTEX
                | wgpu::BufferUsages::COPY_SRC,
        });
        let weights = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("kuchipaku dense weights"),
            size: (nt * 4) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let (gx, gy, row) = dispatch_size(nv as u32, limits.max_compute_workgroups_per_dimension);
        let mut chunks = Vec::new();
        let starts: Vec<usize> = (0..nt).step_by(per_chunk).collect();
        for (ci, &t0) in starts.iter().enumerate() {
            let t1 = (t0 + per_chunk).min(nt);
            let mut dense = vec![[0.0f32; 4]; (t1 - t0) * nv * 2];
            for (ti, t) in face.targets[t0..t1].iter().enumerate() {
                let d = &t.deltas;
                for i in 0..d.len() {
                    let at = (ti * nv + d.vertices[i] as usize) * 2;
                    let (p, n) = (d.positions[i], d.normals[i]);
                    dense[at] = [p[0], p[1], p[2], 0.0];
                    dense[at + 1] = [n[0], n[1], n[2], 0.0];
                }
            }
            let deltas = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("kuchipaku dense deltas"),
                contents: bytemuck::cast_slice(&dense),
                usage: wgpu::BufferUsages::STORAGE,
            });
            let flags = u32::from(ci == 0) | (u32::from(ci + 1 == starts.len()) << 1);
            let params = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("kuchipaku dense params"),
                contents: bytemuck::bytes_of(&Params {
                    n_vertices: nv as u32,
                    first_target: t0 as u32,
                    n_targets: (t1 - t0) as u32,
                    row_threads: row,
                    flags,
                    pad: [0; 3],
                }),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("kuchipaku dense"),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: params.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: weights.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: deltas.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: base_buf.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: out.as_entire_binding(),
                    },
                ],
            });
            chunks.push(Chunk { bind_group });
        }
        Ok(Self {
            device: device.clone(),
            queue: queue.clone(),
            n_targets: nt,
            n_vertices: nv as u32,
            weights,
            out,
            pipeline,
            chunks,
            groups: (gx, gy),
        })
    }

    /// Blends all targets (zero weights included) and submits.
    pub fn blend(&mut self, weights: &[f32]) -> Result<()> {
        crate::face::check_weights(self.n_targets, weights)?;
        self.queue
            .write_buffer(&self.weights, 0, bytemuck::cast_slice(weights));
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("kuchipaku dense"),
            });
        for c in &self.chunks {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("kuchipaku dense"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &c.bind_group, &[]);
            pass.dispatch_workgroups(self.groups.0, self.groups.1, 1);
        }
        self.queue.submit([enc.finish()]);
        Ok(())
    }

    pub fn wait(&self) -> Result<()> {
        crate::gpu::wait(&self.device)
    }

    pub fn read_back(&self) -> Result<BlendedMesh> {
        read_vertices(&self.device, &self.queue, &self.out, self.n_vertices)
    }

    pub fn vertex_buffer(&self) -> &wgpu::Buffer {
        &self.out
    }

    /// Bytes one blend reads and writes: every target's 32 B per vertex, plus the vertex itself.
    pub fn bytes_per_blend(&self) -> u64 {
        let nv = u64::from(self.n_vertices);
        nv * 32 * self.n_targets as u64 + self.chunks.len() as u64 * nv * 64
    }
}
