//! Every WGSL file parses and validates with naga (no GPU needed).

use naga::valid::{Capabilities, ValidationFlags, Validator};

#[test]
fn all_shaders_validate() {
    let shaders = [
        ("blend.wgsl", kuchipaku_morph::gpu::BLEND_WGSL),
        ("dense.wgsl", kuchipaku_morph::dense::DENSE_WGSL),
        ("control.wgsl", kuchipaku_morph::control::CONTROL_WGSL),
        ("render.wgsl", kuchipaku_morph::render::RENDER_WGSL),
    ];
    for (name, src) in shaders {
        let module = naga::front::wgsl::parse_str(src)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
        Validator::new(ValidationFlags::all(), Capabilities::default())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(src)));
        assert!(!module.entry_points.is_empty(), "{name} has no entry point");
    }
}
