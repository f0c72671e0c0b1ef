// Sparse morph-target blend in two passes (see blend.rs for the arithmetic and its CPU twin).
//
// accumulate: one invocation per sparse delta of the active targets; adds
//   round(w * delta * scale) into per-vertex i32 accumulators with atomics (order-independent,
//   so deterministic).
// resolve: one invocation per vertex moved this frame or the last (the rest hold their base); base + acc / scale, normals renormalised, written in the
//   32-byte vertex layout the renderer draws from; the accumulators are zeroed for the next frame.

struct Params {
    // accumulate: all vertices; resolve: the number of `touched` entries.
    n_vertices: u32,
    n_ranges: u32,
    total: u32,
    row_threads: u32,
    pos_scale: f32,
    nrm_scale: f32,
    pos_inv: f32,
    nrm_inv: f32,
}

// A contiguous run of deltas of one active target, and where it starts in invocation space.
struct Range {
    first: u32,
    count: u32,
    start: u32,
    weight: f32,
}

struct Delta {
    dx: f32,
    dy: f32,
    dz: f32,
    vertex: u32,
    nx: f32,
    ny: f32,
    nz: f32,
    pad: u32,
}

struct Vertex {
    position: vec3<f32>,
    one: f32,
    normal: vec3<f32>,
    zero: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> ranges: array<Range>;
@group(0) @binding(2) var<storage, read> deltas: array<Delta>;
@group(0) @binding(3) var<storage, read_write> acc: array<atomic<i32>>;
@group(0) @binding(4) var<storage, read> base: array<Vertex>;
@group(0) @binding(5) var<storage, read_write> out_vertices: array<Vertex>;
// The same buffer as `acc`, bound without atomics for the resolve pass (plain loads are much
// cheaper on some drivers, lavapipe among them); resolve also zeroes it for the next frame, so
// no separate clear pass runs.
@group(0) @binding(6) var<storage, read_write> acc_plain: array<i32>;
// Vertices to resolve this frame (those moved now or last frame); `params.n_vertices` of them.
@group(0) @binding(7) var<storage, read> touched: array<u32>;

fn quantize(w: f32, d: f32, scale: f32) -> i32 {
    return i32(round(w * d * scale));
}

@compute @workgroup_size(64)
fn accumulate(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.y * params.row_threads + gid.x;
    if (i >= params.total) {
        return;
    }
    // Binary search for the range holding invocation i (ranges are sorted by start).
    var lo = 0u;
    var hi = params.n_ranges;
    while (hi - lo > 1u) {
        let mid = (lo + hi) / 2u;
        if (ranges[mid].start <= i) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let r = ranges[lo];
    let d = deltas[r.first + (i - r.start)];
    let a = d.vertex * 6u;
    atomicAdd(&acc[a + 0u], quantize(r.weight, d.dx, params.pos_scale));
    atomicAdd(&acc[a + 1u], quantize(r.weight, d.dy, params.pos_scale));
    atomicAdd(&acc[a + 2u], quantize(r.weight, d.dz, params.pos_scale));
    atomicAdd(&acc[a + 3u], quantize(r.weight, d.nx, params.nrm_scale));
    atomicAdd(&acc[a + 4u], quantize(r.weight, d.ny, params.nrm_scale));
    atomicAdd(&acc[a + 5u], quantize(r.weight, d.nz, params.nrm_scale));
}

@compute @workgroup_size(64)
fn resolve(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.y * params.row_threads + gid.x;
    if (i >= params.n_vertices) {
        return;
    }
    let v = touched[i];
    let a = v * 6u;
    let b = base[v];
    let dp = vec3<f32>(f32(acc_plain[a + 0u]), f32(acc_plain[a + 1u]), f32(acc_plain[a + 2u]));
    let dn = vec3<f32>(f32(acc_plain[a + 3u]), f32(acc_plain[a + 4u]), f32(acc_plain[a + 5u]));
    for (var c = 0u; c < 6u; c++) {
        acc_plain[a + c] = 0;
    }
    let p = b.position + dp * params.pos_inv;
    var n = b.normal + dn * params.nrm_inv;
    let l2 = dot(n, n);
    if (l2 > 1e-30) {
        n = n / sqrt(l2);
    } else {
        n = b.normal;
    }
    out_vertices[v] = Vertex(p, 1.0, n, 0.0);
}
