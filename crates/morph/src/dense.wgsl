// Dense gather blend: one invocation per vertex, looping over every target of a chunk with no
// skipping (the naive baseline that the sparse path in blend.wgsl is measured against, and a
// fallback for meshes where most vertices move in most targets). Float accumulation in target
// order; chunks run in sequence, the first starts from the base, the last renormalises.

struct Params {
    n_vertices: u32,
    first_target: u32,
    n_targets: u32,
    row_threads: u32,
    flags: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

struct Vertex {
    position: vec3<f32>,
    one: f32,
    normal: vec3<f32>,
    zero: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> weights: array<f32>;
// Per target, per vertex: position delta, then normal delta.
@group(0) @binding(2) var<storage, read> deltas: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> base: array<Vertex>;
@group(0) @binding(4) var<storage, read_write> out_vertices: array<Vertex>;

@compute @workgroup_size(64)
fn blend_dense(@builtin(global_invocation_id) gid: vec3<u32>) {
    let v = gid.y * params.row_threads + gid.x;
    if (v >= params.n_vertices) {
        return;
    }
    var p: vec3<f32>;
    var n: vec3<f32>;
    if ((params.flags & 1u) != 0u) {
        p = base[v].position;
        n = base[v].normal;
    } else {
        p = out_vertices[v].position;
        n = out_vertices[v].normal;
    }
    for (var t = 0u; t < params.n_targets; t++) {
        let w = weights[params.first_target + t];
        let at = (t * params.n_vertices + v) * 2u;
        p += w * deltas[at].xyz;
        n += w * deltas[at + 1u].xyz;
    }
    if ((params.flags & 2u) != 0u) {
        let l2 = dot(n, n);
        if (l2 > 1e-30) {
            n = n / sqrt(l2);
        } else {
            n = base[v].normal;
        }
    }
    out_vertices[v] = Vertex(p, 1.0, n, 0.0);
}
