// Control-point deformation: each influenced vertex moves by Σ_j φ_vj · ΔM_j, the artist's
// offsets of the control points it hangs from, added after the morph-target blend.

struct Params {
    n_influenced: u32,
    row_threads: u32,
    pad0: u32,
    pad1: u32,
}

struct Influence {
    point: u32,
    weight: f32,
}

struct Vertex {
    position: vec3<f32>,
    one: f32,
    normal: vec3<f32>,
    zero: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> vertex_ids: array<u32>;
// influences of vertex_ids[i] are influences[starts[i] .. starts[i + 1]]
@group(0) @binding(2) var<storage, read> starts: array<u32>;
@group(0) @binding(3) var<storage, read> influences: array<Influence>;
@group(0) @binding(4) var<storage, read> point_offsets: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> out_vertices: array<Vertex>;

@compute @workgroup_size(64)
fn apply_controls(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.y * params.row_threads + gid.x;
    if (i >= params.n_influenced) {
        return;
    }
    let v = vertex_ids[i];
    var d = vec3<f32>(0.0);
    for (var j = starts[i]; j < starts[i + 1u]; j++) {
        let inf = influences[j];
        d = d + inf.weight * point_offsets[inf.point].xyz;
    }
    out_vertices[v].position = out_vertices[v].position + d;
}
