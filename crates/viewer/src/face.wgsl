// Lit face: the morph crate's blended vertices (position, 1, normal, 0), one draw per primitive.

struct Globals {
    view_proj: mat4x4<f32>,
    model: mat4x4<f32>,
    // xyz: direction towards the key light (view space follows the camera), w unused.
    light: vec4<f32>,
};

struct Material {
    color: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;
@group(1) @binding(0) var<uniform> material: Material;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
};

@vertex
fn vs_main(@location(0) position: vec4<f32>, @location(1) normal: vec4<f32>) -> VsOut {
    var out: VsOut;
    let world = globals.model * vec4<f32>(position.xyz, 1.0);
    out.clip = globals.view_proj * world;
    out.normal = normalize((globals.model * vec4<f32>(normal.xyz, 0.0)).xyz);
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let key = max(dot(n, normalize(globals.light.xyz)), 0.0);
    let fill = max(dot(n, normalize(vec3<f32>(-0.6, 0.2, 0.4))), 0.0) * 0.25;
    let lit = material.color.rgb * (0.22 + 0.8 * key + fill);
    // egui composites in gamma space: encode here.
    return vec4<f32>(pow(clamp(lit, vec3<f32>(0.0), vec3<f32>(1.0)), vec3<f32>(1.0 / 2.2)), 1.0);
}

// Blit of the offscreen image into egui's pass: one triangle covering the viewport.
@group(0) @binding(0) var image: texture_2d<f32>;
@group(0) @binding(1) var image_sampler: sampler;

struct BlitOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_blit(@builtin(vertex_index) i: u32) -> BlitOut {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var out: BlitOut;
    out.clip = vec4<f32>(uv * vec2<f32>(2.0, -2.0) + vec2<f32>(-1.0, 1.0), 0.0, 1.0);
    out.uv = uv;
    return out;
}

@fragment
fn fs_blit(in: BlitOut) -> @location(0) vec4<f32> {
    return textureSample(image, image_sampler, in.uv);
}
