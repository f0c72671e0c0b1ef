// The game's own shader: it draws kuchipaku's blended vertices straight from the storage buffer
// the morph compute pass wrote (bound here as a vertex buffer).

struct Camera {
    view_proj: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> camera: Camera;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
}

@vertex
fn vs_main(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> VsOut {
    var out: VsOut;
    out.clip = camera.view_proj * vec4<f32>(position, 1.0);
    out.normal = normal;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let light = max(dot(n, normalize(vec3<f32>(-0.4, 0.5, 0.8))), 0.0);
    let skin = vec3<f32>(0.85, 0.68, 0.6);
    return vec4<f32>(skin * (0.25 + 0.75 * light), 1.0);
}
