//! Blend cost per frame: sparse GPU (lavapipe or a real GPU), dense-all-targets GPU, and the CPU
//! twin, on the ICT face (55 targets) and a synthetic 200k-vertex, 52-target mesh with 6 active;
//! bytes moved per frame and the fraction of memcpy bandwidth measured in the same run.
//!
//! `WGPU_BACKEND=vulkan cargo bench -p kuchipaku-morph --bench blend`

use criterion::{Criterion, criterion_group};
use kuchipaku_morph::dense::DenseGpuBlender;
use kuchipaku_morph::{Context, CpuBlender, Face, GpuBlender, synthetic};
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

fn median(mut f: impl FnMut(), runs: usize) -> Duration {
    f();
    let mut t: Vec<Duration> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed()
        })
        .collect();
    t.sort();
    t[runs / 2]
}

/// memcpy bandwidth (bytes read + written per second) over a buffer larger than the caches.
fn memcpy_bandwidth() -> f64 {
    let n = 64 << 20;
    let src = vec![1u8; n];
    let mut dst = vec![0u8; n];
    let d = median(
        || {
            dst.copy_from_slice(black_box(&src));
            black_box(&dst);
        },
        15,
    );
    2.0 * n as f64 / d.as_secs_f64()
}

/// Weights with `active` of the targets non-zero, changing every call so no frame is skipped.
fn weights(n: usize, active: usize, frame: usize) -> Vec<f32> {
    let mut w = vec![0.0; n];
    for i in 0..active.min(n) {
        w[(i * 7 + 3) % n] = 0.3 + 0.5 * (((frame + i) as f32) * 0.37).sin().abs();
    }
    w
}

struct Row {
    mesh: String,
    path: &'static str,
    ms: f64,
    bytes: u64,
}

fn measure(
    ctx: &Context,
    name: &str,
    face: &Face,
    active: usize,
    c: &mut Criterion,
    rows: &mut Vec<Row>,
) {
    let n = face.targets.len();
    let mut frame = 0usize;
    let mut gpu = GpuBlender::new(&ctx.device, &ctx.queue, face).expect("gpu blender");
    let mut cpu = CpuBlender::new(face);
    let mut dense = DenseGpuBlender::new(&ctx.device, &ctx.queue, face).expect("dense blender");
    let mut group = c.benchmark_group(name);
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    group.bench_function("gpu_sparse", |b| {
        b.iter(|| {
            frame += 1;
            gpu.blend(&weights(n, active, frame)).expect("blend");
            gpu.wait().expect("wait");
        })
    });
    group.bench_function("gpu_dense_all", |b| {
        b.iter(|| {
            frame += 1;
            dense.blend(&weights(n, active, frame)).expect("blend");
            dense.wait().expect("wait");
        })
    });
    group.bench_function("cpu_sparse", |b| {
        b.iter(|| {
            frame += 1;
            black_box(cpu.blend(&weights(n, active, frame)).expect("blend"));
        })
    });
    group.finish();
    // Medians for the summary table (same work as above).
    let t_gpu = median(
        || {
            frame += 1;
            gpu.blend(&weights(n, active, frame)).expect("blend");
            gpu.wait().expect("wait");
        },
        30,
    );
    let gpu_bytes = gpu.last_bytes_moved();
    let t_dense = median(
        || {
            frame += 1;
            dense.blend(&weights(n, active, frame)).expect("blend");
            dense.wait().expect("wait");
        },
        15,
    );
    let t_cpu = median(
        || {
            frame += 1;
            black_box(cpu.blend(&weights(n, active, frame)).expect("blend"));
        },
        30,
    );
    let active_deltas = gpu.last_active_deltas();
    let nv = face.vertex_count() as u64;
    // CPU: deltas read (32 B) + 6 i32 read-modify-write, clear + resolve per vertex.
    let cpu_bytes = active_deltas * (32 + 48) + nv * (24 + 24 + 24 + 24 + 24);
    let mesh = format!(
        "{name} ({} v, {} t, {} active, {} active deltas)",
        nv, n, active, active_deltas
    );
    rows.push(Row {
        mesh: mesh.clone(),
        path: "GPU sparse",
        ms: t_gpu.as_secs_f64() * 1e3,
        bytes: gpu_bytes,
    });
    rows.push(Row {
        mesh: mesh.clone(),
        path: "GPU dense, all targets",
        ms: t_dense.as_secs_f64() * 1e3,
        bytes: dense.bytes_per_blend(),
    });
    rows.push(Row {
        mesh,
        path: "CPU sparse (1 thread)",
        ms: t_cpu.as_secs_f64() * 1e3,
        bytes: cpu_bytes,
    });
}

fn benches(c: &mut Criterion) {
    let ctx = Context::headless().unwrap_or_else(|e| panic!("{e}"));
    let mut rows = Vec::new();
    let ict = Face::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/face/ict_face_arkit.glb"),
    )
    .expect("ICT face");
    // A viseme on this face uses about 6 targets.
    measure(&ctx, "ict_face", &ict, 6, c, &mut rows);
    let synth = synthetic::grid_face(200_000, 52, 0.05, 1).expect("synthetic face");
    measure(&ctx, "synthetic_200k", &synth, 6, c, &mut rows);
    let bw = memcpy_bandwidth();
    println!("\nadapter: {}", ctx.describe());
    println!("memcpy bandwidth (read+write): {:.2} GB/s\n", bw / 1e9);
    println!("| mesh | path | ms/frame | MB moved/frame | GB/s | % of memcpy |");
    println!("|---|---|---:|---:|---:|---:|");
    for r in &rows {
        let gbs = r.bytes as f64 / (r.ms * 1e-3) / 1e9;
        println!(
            "| {} | {} | {:.3} | {:.2} | {:.2} | {:.0}% |",
            r.mesh,
            r.path,
            r.ms,
            r.bytes as f64 / 1e6,
            gbs,
            100.0 * gbs * 1e9 / bw
        );
    }
    for pair in rows.chunks(3) {
        println!(
            "{}: dense-all / sparse GPU = {:.1}×",
            pair[0].mesh,
            pair[1].ms / pair[0].ms
        );
    }
}

criterion_group!(group, benches);

fn main() {
    group();
    Criterion::default().configure_from_args().final_summary();
}
