// The face renderer's one lit pass: two directional lights (turned with the camera on the CPU) +
// ambient + a touch of specular, per-material base colour (selected by instance index), two-sided.
// It writes linear colour; the target's sRGB format encodes it.

struct Globals {
    view_proj: mat4x4<f32>,
    model: mat4x4<f32>,
    // Inverse transpose of the model matrix (for normals).
    normal_matrix: mat4x4<f32>,
    key_dir: vec4<f32>,
    key_color: vec4<f32>,
    fill_dir: vec4<f32>,
    fill_color: vec4<f32>,
    ambient: vec4<f32>,
    eye: vec4<f32>,
    colors: array<vec4<f32>, 64>,
}

@group(0) @binding(0) var<uniform> g: Globals;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) material: u32,
}

@vertex
fn vs_main(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @builtin(instance_index) instance: u32,
) -> VsOut {
    let world = g.model * vec4<f32>(position, 1.0);
    var out: VsOut;
    out.clip = g.view_proj * world;
    out.world_pos = world.xyz;
    out.normal = (g.normal_matrix * vec4<f32>(normal, 0.0)).xyz;
    out.material = min(instance, 63u);
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    let v = normalize(g.eye.xyz - in.world_pos);
    // Two-sided: inner surfaces (mouth interior) are lit from the viewer's side.
    if (dot(n, v) < 0.0) {
        n = -n;
    }
    let base = g.colors[in.material];
    let key = max(dot(n, -g.key_dir.xyz), 0.0);
    let fill = max(dot(n, -g.fill_dir.xyz), 0.0);
    let h = normalize(v - g.key_dir.xyz);
    let spec = pow(max(dot(n, h), 0.0), 32.0) * 0.15;
    let lit = base.rgb * (g.ambient.rgb + key * g.key_color.rgb + fill * g.fill_color.rgb) + spec * g.key_color.rgb;
    return vec4<f32>(lit, 1.0);
}
