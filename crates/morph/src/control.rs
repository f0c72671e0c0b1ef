//! Control points, the method's second deformation: handles placed on the face whose motion
//! drives nearby vertices through smooth per-vertex weights.
//!
//! A control point sits on a vertex, so the morph blend moves it exactly like that vertex: its
//! position at a frame is `rest + Σ_k w_k·Δ_k(vertex) + ΔM_j`, the same ΔC as the mesh. The
//! artist's offsets ΔM_j (`Scene::control_tweaks`) then move the surrounding vertices by
//! `Σ_j φ_vj·ΔM_j`, with compactly supported weights
//! `φ_vj = k(d_vj / R) / max(1, Σ_j k(d_vj / R))`, `k(x) = (1 − x²)²` for x < 1:
//! smooth, zero at the edge of each handle's reach, never more than a partition of unity.

use crate::blend::BlendedMesh;
use crate::character::Character;
use crate::error::{Error, Result};
use crate::face::Face;
#[cfg(feature = "gpu")]
use crate::gpu::{GpuBlender, dispatch_size};
use crate::scene::Scene;
#[cfg(feature = "gpu")]
use bytemuck::{Pod, Zeroable};
#[cfg(feature = "gpu")]
use wgpu::util::DeviceExt;

/// WGSL source of the control-point kernel.
#[cfg(feature = "gpu")]
pub const CONTROL_WGSL: &str = include_str!("control.wgsl");

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlPoint {
    /// Vertex (global index) the point sits on.
    pub vertex: u32,
    /// Rest position in mesh space.
    pub rest: [f32; 3],
}

/// A vertex is in a target's region when the target moves it by at least this fraction of its
/// largest delta (lower values pull in the whole jaw and neck of a face for `jawOpen`).
pub const REGION_FRACTION: f32 = 0.3;

/// How many handles [`ControlRig::for_mouth`] puts on the lips, and how far each reaches (× the
/// mean spacing between neighbouring points). Twelve cover both lips and the corners of an
/// ARKit face without crowding; a reach a bit over one spacing makes neighbours blend smoothly.
pub const MOUTH_POINT_COUNT: usize = 12;
pub const MOUTH_POINT_REACH: f32 = 1.2;

/// A vertex is a candidate mouth handle when a lip target moves it by at least this fraction of
/// the target's largest delta: tighter than [`REGION_FRACTION`], which reaches the cheeks and
/// the neck for smile and stretch shapes.
const LIP_FRACTION: f32 = 0.6;

/// Control points and the per-vertex weights that bind the mesh to them.
#[derive(Debug, Clone)]
pub struct ControlRig {
    pub points: Vec<ControlPoint>,
    /// Reach of each point (mesh units).
    pub radius: f32,
    /// Influenced vertices, ascending.
    vertex_ids: Vec<u32>,
    /// `starts[i]..starts[i+1]` indexes `influences` for `vertex_ids[i]`.
    starts: Vec<u32>,
    influences: Vec<(u32, f32)>,
    n_vertices: usize,
}

impl ControlRig {
    /// Places `count` control points on the vertices that `targets` move (e.g. the mouth
    /// shapes' targets), spread by farthest-point sampling, each reaching `reach` × the mean
    /// spacing between points.
    pub fn from_region(face: &Face, targets: &[usize], count: usize, reach: f32) -> Result<Self> {
        let base = face.base_positions();
        let mut moved: Vec<u32> = Vec::new();
        for &k in targets {
            let t = face.targets.get(k).ok_or(Error::NoTarget { index: k })?;
            let thresh = t.max_abs_position * REGION_FRACTION;
            moved.extend(
                t.deltas
                    .vertices
                    .iter()
                    .zip(&t.deltas.positions)
                    .filter(|(_, d)| d.iter().any(|c| c.abs() > thresh))
                    .map(|(&v, _)| v),
            );
        }
        moved.sort_unstable();
        moved.dedup();
        if moved.is_empty() || count == 0 {
            return Err(Error::NoMovingVertices);
        }
        // Farthest-point sampling, starting from the vertex nearest the region's centre.
        let dist2 = |a: [f32; 3], b: [f32; 3]| (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f32>();
        let centre = crate::face::Bounds::of(moved.iter().map(|&v| base[v as usize])).center();
        let first = moved
            .iter()
            .copied()
            .min_by(|&a, &b| {
                dist2(base[a as usize], centre).total_cmp(&dist2(base[b as usize], centre))
            })
            .unwrap_or(moved[0]);
        let mut chosen = vec![first];
        let mut nearest: Vec<f32> = moved
            .iter()
            .map(|&v| dist2(base[v as usize], base[first as usize]))
            .collect();
        while chosen.len() < count.min(moved.len()) {
            let (i, _) = nearest
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .unwrap_or((0, &0.0));
            let v = moved[i];
            chosen.push(v);
            for (n, &m) in nearest.iter_mut().zip(&moved) {
                *n = n.min(dist2(base[m as usize], base[v as usize]));
            }
        }
        let points: Vec<ControlPoint> = chosen
            .iter()
            .map(|&v| ControlPoint {
                vertex: v,
                rest: base[v as usize],
            })
            .collect();
        let spacing = if points.len() > 1 {
            points
                .iter()
                .map(|p| {
                    points
                        .iter()
                        .filter(|q| q.vertex != p.vertex)
                        .map(|q| dist2(p.rest, q.rest))
                        .fold(f32::INFINITY, f32::min)
                        .sqrt()
                })
                .sum::<f32>()
                / points.len() as f32
        } else {
            face.bounds.extent() * 0.05
        };
        let radius = (spacing * reach.max(0.1)).max(1e-9);
        Ok(Self::with_points(face, points, radius))
    }

    /// A rig from given points (e.g. read from glTF extras) and reach.
    pub fn with_points(face: &Face, points: Vec<ControlPoint>, radius: f32) -> Self {
        let base = face.base_positions();
        let mut vertex_ids = Vec::new();
        let mut starts = vec![0u32];
        let mut influences = Vec::new();
        let r2 = radius * radius;
        for (v, p) in base.iter().enumerate() {
            let mut ks: Vec<(u32, f32)> = Vec::new();
            for (j, c) in points.iter().enumerate() {
                let d2 = (0..3).map(|i| (p[i] - c.rest[i]).powi(2)).sum::<f32>();
                if d2 < r2 {
                    let x = d2 / r2;
                    ks.push((j as u32, (1.0 - x) * (1.0 - x)));
                }
            }
            if ks.is_empty() {
                continue;
            }
            let sum: f32 = ks.iter().map(|k| k.1).sum();
            let norm = sum.max(1.0);
            vertex_ids.push(v as u32);
            influences.extend(ks.into_iter().map(|(j, k)| (j, k / norm)));
            starts.push(influences.len() as u32);
        }
        Self {
            points,
            radius,
            vertex_ids,
            starts,
            influences,
            n_vertices: base.len(),
        }
    }

    /// The rig the viewer edits and every output applies: [`MOUTH_POINT_COUNT`] handles spread
    /// by farthest-point sampling over the lips (the targets of `character`'s mouth shapes,
    /// less any whose region is far larger than the typical one's, such as a jaw opener), each
    /// reaching [`MOUTH_POINT_REACH`] × their mean spacing. The same face and mapping always
    /// give the same points, so the point indices saved in a project stay valid.
    pub fn for_mouth(face: &Face, character: &Character) -> Result<Self> {
        let targets: Vec<usize> = character
            .mouth_targets()
            .into_iter()
            .filter_map(|n| face.target_index(n))
            .collect();
        if targets.is_empty() {
            return Err(Error::NoMouthTargets);
        }
        let targets = lip_targets(face, targets);
        lip_rig(face, &targets)
    }

    /// Vertices point `j` moves and by what share of its offset (`φ_vj`), ascending by vertex.
    pub fn point_influence(&self, j: usize) -> Vec<(u32, f32)> {
        let mut out = Vec::new();
        for (i, &v) in self.vertex_ids.iter().enumerate() {
            for &(p, w) in &self.influences[self.starts[i] as usize..self.starts[i + 1] as usize] {
                if p as usize == j && w != 0.0 {
                    out.push((v, w));
                }
            }
        }
        out
    }

    /// Number of vertices the points move.
    pub fn influenced_vertices(&self) -> usize {
        self.vertex_ids.len()
    }

    /// ΔM_j at time `t` from the scene's control tweaks (zero for points without curves).
    pub fn offsets_at(&self, scene: &Scene, t: f64) -> Vec<[f32; 3]> {
        let mut out = vec![[0.0; 3]; self.points.len()];
        for (&j, curves) in &scene.control_tweaks {
            if let Some(o) = out.get_mut(j as usize) {
                *o = std::array::from_fn(|c| curves[c].eval(t));
            }
        }
        out
    }

    /// Where the control points are after the morph blend and their offsets:
    /// `rest + ΔC(vertex) + ΔM_j` (for drawing handles).
    pub fn point_positions(&self, blended: &BlendedMesh, offsets: &[[f32; 3]]) -> Vec<[f32; 3]> {
        self.points
            .iter()
            .enumerate()
            .map(|(j, p)| {
                let b = blended
                    .positions
                    .get(p.vertex as usize)
                    .copied()
                    .unwrap_or(p.rest);
                let o = offsets.get(j).copied().unwrap_or([0.0; 3]);
                [b[0] + o[0], b[1] + o[1], b[2] + o[2]]
            })
            .collect()
    }

    fn check(&self, offsets: &[[f32; 3]]) -> Result<()> {
        if offsets.len() != self.points.len() {
            return Err(Error::CountMismatch {
                what: "control offsets",
                got: offsets.len(),
                per: "control points",
                expected: self.points.len(),
            });
        }
        if offsets.iter().flatten().any(|c| !c.is_finite()) {
            return Err(Error::NonFinite {
                what: "control offset",
            });
        }
        Ok(())
    }

    /// CPU twin of the GPU kernel: moves `mesh` by the offsets (normals are left as blended).
    pub fn apply(&self, mesh: &mut BlendedMesh, offsets: &[[f32; 3]]) -> Result<()> {
        self.check(offsets)?;
        if mesh.positions.len() != self.n_vertices {
            return Err(Error::OtherFace {
                what: "the mesh and the control rig",
            });
        }
        for (i, &v) in self.vertex_ids.iter().enumerate() {
            let mut d = [0.0f32; 3];
            for &(j, w) in &self.influences[self.starts[i] as usize..self.starts[i + 1] as usize] {
                let o = offsets[j as usize];
                for c in 0..3 {
                    d[c] += w * o[c];
                }
            }
            let p = &mut mesh.positions[v as usize];
            for c in 0..3 {
                p[c] += d[c];
            }
        }
        Ok(())
    }
}

/// See [`ControlRig::for_mouth`].
fn lip_targets(face: &Face, targets: Vec<usize>) -> Vec<usize> {
    let region = |k: usize| {
        let t = &face.targets[k];
        let thresh = t.max_abs_position * REGION_FRACTION;
        t.deltas
            .positions
            .iter()
            .filter(|d| d.iter().any(|c| c.abs() > thresh))
            .count()
    };
    let sizes: Vec<(usize, usize)> = targets.iter().map(|&k| (k, region(k))).collect();
    let mut sorted: Vec<usize> = sizes.iter().map(|s| s.1).filter(|&n| n > 0).collect();
    sorted.sort_unstable();
    let Some(&median) = sorted.get(sorted.len() / 2) else {
        return targets;
    };
    let lips: Vec<usize> = sizes
        .iter()
        .filter(|(_, n)| *n > 0 && *n <= median * 3)
        .map(|s| s.0)
        .collect();
    if lips.is_empty() { targets } else { lips }
}

/// See [`ControlRig::for_mouth`].
fn lip_rig(face: &Face, targets: &[usize]) -> Result<ControlRig> {
    let base = face.base_positions();
    let mut moved: Vec<u32> = targets
        .iter()
        .flat_map(|&k| {
            let t = &face.targets[k];
            let thresh = t.max_abs_position * LIP_FRACTION;
            t.deltas
                .vertices
                .iter()
                .zip(&t.deltas.positions)
                .filter(move |(_, d)| d.iter().any(|c| c.abs() > thresh))
                .map(|(&v, _)| v)
        })
        .collect();
    moved.sort_unstable();
    moved.dedup();
    let pos = |v: u32| glam::Vec3::from(base[v as usize]);
    let centre = moved.iter().map(|&v| pos(v)).sum::<glam::Vec3>() / moved.len().max(1) as f32;
    let Some(first) = moved
        .iter()
        .copied()
        .min_by(|&a, &b| pos(a).distance(centre).total_cmp(&pos(b).distance(centre)))
    else {
        return Err(Error::NoMovingVertices);
    };
    let mut chosen = vec![first];
    let mut nearest: Vec<f32> = moved.iter().map(|&v| pos(v).distance(pos(first))).collect();
    while chosen.len() < MOUTH_POINT_COUNT.min(moved.len()) {
        let Some((i, _)) = nearest.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)) else {
            break;
        };
        let v = moved[i];
        chosen.push(v);
        for (n, &m) in nearest.iter_mut().zip(&moved) {
            *n = n.min(pos(m).distance(pos(v)));
        }
    }
    let spacing = if chosen.len() > 1 {
        chosen
            .iter()
            .map(|&a| {
                chosen
                    .iter()
                    .filter(|&&b| b != a)
                    .map(|&b| pos(a).distance(pos(b)))
                    .fold(f32::INFINITY, f32::min)
            })
            .sum::<f32>()
            / chosen.len() as f32
    } else {
        face.bounds.extent() * 0.05
    };
    let points = chosen
        .iter()
        .map(|&v| ControlPoint {
            vertex: v,
            rest: base[v as usize],
        })
        .collect();
    Ok(ControlRig::with_points(
        face,
        points,
        (spacing * MOUTH_POINT_REACH).max(1e-6),
    ))
}

/// Control-point offsets ΔM_j per frame and the rig they move: the second half of ΔM, after the
/// target-weight tweaks that are already in the weights.
#[derive(Debug, Clone, Copy)]
pub struct ControlFrames<'a> {
    pub rig: &'a ControlRig,
    /// One offset per control point for every frame rendered or exported.
    pub offsets: &'a [Vec<[f32; 3]>],
}

#[cfg(feature = "gpu")]
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Params {
    n_influenced: u32,
    row_threads: u32,
    pad: [u32; 2],
}

/// The rig on the GPU, applied to a [`GpuBlender`]'s output after each blend.
#[cfg(feature = "gpu")]
pub struct GpuControl {
    device: wgpu::Device,
    queue: wgpu::Queue,
    rig: ControlRig,
    offsets: wgpu::Buffer,
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    groups: (u32, u32),
}

#[cfg(feature = "gpu")]
impl GpuControl {
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        rig: &ControlRig,
        blender: &GpuBlender,
    ) -> Result<Self> {
        if blender.face().vertex_count() != rig.n_vertices {
            return Err(Error::OtherFace {
                what: "the control rig and the blender",
            });
        }
        let storage = |label, contents: &[u8]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            })
        };
        let n = rig.vertex_ids.len() as u32;
        let ids = if rig.vertex_ids.is_empty() {
            vec![0u32]
        } else {
            rig.vertex_ids.clone()
        };
        let infl: Vec<[u32; 2]> = rig
            .influences
            .iter()
            .map(|&(j, w)| [j, w.to_bits()])
            .chain(std::iter::once([0, 0]))
            .collect();
        let ids_buf = storage("kuchipaku control ids", bytemuck::cast_slice(&ids));
        let starts_buf = storage(
            "kuchipaku control starts",
            bytemuck::cast_slice(&rig.starts),
        );
        let infl_buf = storage("kuchipaku control influences", bytemuck::cast_slice(&infl));
        let offsets = storage(
            "kuchipaku control offsets",
            &vec![0u8; rig.points.len().max(1) * 16],
        );
        let (gx, gy, row) = dispatch_size(n, device.limits().max_compute_workgroups_per_dimension);
        let params = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("kuchipaku control params"),
            contents: bytemuck::bytes_of(&Params {
                n_influenced: n,
                row_threads: row,
                pad: [0; 2],
            }),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("kuchipaku control.wgsl"),
            source: wgpu::ShaderSource::Wgsl(CONTROL_WGSL.into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("kuchipaku controls"),
            layout: None,
            module: &module,
            entry_point: Some("apply_controls"),
            compilation_options: Default::default(),
            cache: None,
        });
        fn e(binding: u32, b: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: b.as_entire_binding(),
            }
        }
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("kuchipaku controls"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                e(0, &params),
                e(1, &ids_buf),
                e(2, &starts_buf),
                e(3, &infl_buf),
                e(4, &offsets),
                e(5, blender.vertex_buffer()),
            ],
        });
        Ok(Self {
            device: device.clone(),
            queue: queue.clone(),
            rig: rig.clone(),
            offsets,
            pipeline,
            bind_group,
            groups: (gx, gy),
        })
    }

    /// Blends `weights` and then applies the control offsets, in one submission. The blend is
    /// always re-run (the offsets are added to its output, so a skipped blend would add twice).
    pub fn blend(
        &mut self,
        blender: &mut GpuBlender,
        weights: &[f32],
        offsets: &[[f32; 3]],
    ) -> Result<()> {
        self.rig.check(offsets)?;
        blender.face().check_weights(weights)?;
        let padded: Vec<[f32; 4]> = offsets.iter().map(|o| [o[0], o[1], o[2], 0.0]).collect();
        if !padded.is_empty() {
            self.queue
                .write_buffer(&self.offsets, 0, bytemuck::cast_slice(&padded));
        }
        blender.invalidate();
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("kuchipaku controls"),
            });
        blender.encode(&mut enc, weights)?;
        if !self.rig.vertex_ids.is_empty() {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("kuchipaku controls"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.dispatch_workgroups(self.groups.0, self.groups.1, 1);
        }
        self.queue.submit([enc.finish()]);
        Ok(())
    }

    pub fn rig(&self) -> &ControlRig {
        &self.rig
    }
}
