//! GPU vs CPU blends, and both against the numeric expectations of `tests/data/expected`.

use kuchipaku_morph::{BlendedMesh, Context, CpuBlender, Error, Face, GpuBlender};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn data() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

fn ict_face() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/face/ict_face_arkit.glb")
}

/// Every glTF model under tests/data (originals and quantized regenerations).
fn models() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for model in std::fs::read_dir(data()).unwrap() {
        let model = model.unwrap().path();
        if !model.is_dir() || model.ends_with("expected") {
            continue;
        }
        for variant in std::fs::read_dir(&model).unwrap() {
            let variant = variant.unwrap().path();
            if !variant.is_dir() {
                continue;
            }
            for f in std::fs::read_dir(&variant).unwrap() {
                let f = f.unwrap().path();
                if f.extension().is_some_and(|e| e == "gltf") {
                    out.push(f);
                }
            }
        }
    }
    out.sort();
    assert!(out.len() >= 8, "test models missing: {out:?}");
    out
}

fn gpu() -> Context {
    Context::headless().unwrap_or_else(|e| {
        panic!("GPU tests need an adapter: {e}. Install lavapipe with `apt-get install mesa-vulkan-drivers` and run with WGPU_BACKEND=vulkan")
    })
}

/// |a−b| ≤ 1e-5·max(|b|, scale): relative, with the model's size as the floor so coordinates
/// near zero are not held to an absolute 0.
fn assert_close(what: &str, a: &[[f32; 3]], b: &[[f32; 3]], scale: f32) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let mut worst = 0.0f32;
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        for c in 0..3 {
            let tol = 1e-5 * y[c].abs().max(scale);
            let err = (x[c] - y[c]).abs();
            worst = worst.max(err / tol);
            assert!(
                err <= tol,
                "{what}: vertex {i}[{c}]: {} vs {} (tol {tol})",
                x[c],
                y[c]
            );
        }
    }
    eprintln!("{what}: worst error {:.3} of tolerance", worst);
}

fn weight_sets(n: usize, seed: u64) -> Vec<Vec<f32>> {
    let mut s = seed;
    let mut rnd = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 33) as f32 / (1u64 << 31) as f32) * 2.0 - 1.0
    };
    let mut sets = vec![vec![0.0; n], vec![1.0; n], vec![0.5; n]];
    for k in 0..n.min(8) {
        let mut w = vec![0.0; n];
        w[k] = 1.0;
        sets.push(w);
    }
    // Sparse random weights including negatives and values above 1.
    for _ in 0..4 {
        sets.push(
            (0..n)
                .map(|_| {
                    let r = rnd();
                    if r.abs() < 0.5 { 0.0 } else { r * 1.5 }
                })
                .collect(),
        );
    }
    sets
}

fn check_gpu_vs_cpu(ctx: &Context, path: &Path) {
    let face = Face::load(path).unwrap_or_else(|e| panic!("{e}"));
    let mut cpu = CpuBlender::new(&face);
    let mut gpu = GpuBlender::new(&ctx.device, &ctx.queue, &face).unwrap();
    let scale = face.bounds.extent().max(1e-6);
    for (i, w) in weight_sets(face.targets.len(), 7).iter().enumerate() {
        let c: BlendedMesh = cpu.blend(w).unwrap().clone();
        gpu.blend(w).unwrap();
        let g = gpu.read_back().unwrap();
        let name = format!("{} set {i}", path.display());
        assert_close(
            &format!("{name} positions"),
            &g.positions,
            &c.positions,
            scale,
        );
        assert_close(&format!("{name} normals"), &g.normals, &c.normals, 1.0);
    }
}

#[test]
fn gpu_matches_cpu_on_every_model() {
    let ctx = gpu();
    eprintln!("adapter: {}", ctx.describe());
    for m in models() {
        check_gpu_vs_cpu(&ctx, &m);
    }
}

#[test]
fn gpu_matches_cpu_on_ict_face() {
    let ctx = gpu();
    check_gpu_vs_cpu(&ctx, &ict_face());
}

fn vec3s(v: &Value) -> Vec<[f32; 3]> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let p = p.as_array().unwrap();
            [
                p[0].as_f64().unwrap() as f32,
                p[1].as_f64().unwrap() as f32,
                p[2].as_f64().unwrap() as f32,
            ]
        })
        .collect()
}

/// The CPU and GPU blends against the Python reference (exact lists for small meshes,
/// count/sum/min/max for large ones).
#[test]
fn blends_match_expected_json() {
    let ctx = gpu();
    let mut checked = 0;
    for exp_path in std::fs::read_dir(data().join("expected")).unwrap() {
        let exp_path = exp_path.unwrap().path();
        let exp: Value =
            serde_json::from_str(&std::fs::read_to_string(&exp_path).unwrap()).unwrap();
        let model = data().join(exp["source"].as_str().unwrap());
        let face = Face::load(&model).unwrap();
        let mesh = exp["meshes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["mesh"] == face.mesh_index)
            .unwrap();
        let mut cpu = CpuBlender::new(&face);
        let mut gpu_b = GpuBlender::new(&ctx.device, &ctx.queue, &face).unwrap();
        let scale = face.bounds.extent();
        for (case, w) in mesh["cases"].as_object().unwrap() {
            let w: Vec<f32> = w
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap() as f32)
                .collect();
            let c = cpu.blend(&w).unwrap().clone();
            gpu_b.blend(&w).unwrap();
            let g = gpu_b.read_back().unwrap();
            for (pi, prim) in mesh["primitives"].as_array().unwrap().iter().enumerate() {
                let p = &face.primitives[pi];
                let range = p.first_vertex as usize..p.first_vertex as usize + p.positions.len();
                for (attr, ours_c, ours_g) in [
                    (
                        "POSITION",
                        &c.positions[range.clone()],
                        &g.positions[range.clone()],
                    ),
                    (
                        "NORMAL",
                        &c.normals[range.clone()],
                        &g.normals[range.clone()],
                    ),
                ] {
                    let Some(e) = prim["attributes"].get(attr).map(|a| &a[case]) else {
                        continue;
                    };
                    let what = format!("{} {case} prim {pi} {attr}", model.display());
                    let s = if attr == "NORMAL" { 1.0 } else { scale };
                    if e.is_array() {
                        let e = vec3s(e);
                        assert_close(&format!("{what} cpu"), ours_c, &e, s);
                        assert_close(&format!("{what} gpu"), ours_g, &e, s);
                    } else {
                        for (who, ours) in [("cpu", ours_c), ("gpu", ours_g)] {
                            assert_eq!(e["count"].as_u64().unwrap() as usize, ours.len());
                            for c in 0..3 {
                                let min = ours.iter().map(|v| v[c]).fold(f32::INFINITY, f32::min);
                                let max =
                                    ours.iter().map(|v| v[c]).fold(f32::NEG_INFINITY, f32::max);
                                let sum: f64 = ours.iter().map(|v| f64::from(v[c])).sum();
                                let (emin, emax, esum) = (
                                    e["min"][c].as_f64().unwrap(),
                                    e["max"][c].as_f64().unwrap(),
                                    e["sum"][c].as_f64().unwrap(),
                                );
                                let tol = 1e-5 * f64::from(s);
                                assert!(
                                    (f64::from(min) - emin).abs() <= tol.max(1e-5 * emin.abs()),
                                    "{what} {who} min[{c}] {min} vs {emin}"
                                );
                                assert!(
                                    (f64::from(max) - emax).abs() <= tol.max(1e-5 * emax.abs()),
                                    "{what} {who} max[{c}] {max} vs {emax}"
                                );
                                // The reference rounds the sum to 1e-6 and each of n values to 1e-7.
                                let stol = 1e-5
                                    * ours.iter().map(|v| f64::from(v[c].abs())).sum::<f64>()
                                    + 1e-6
                                    + ours.len() as f64 * 5e-8;
                                assert!(
                                    (sum - esum).abs() <= stol,
                                    "{what} {who} sum[{c}] {sum} vs {esum}"
                                );
                            }
                        }
                    }
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 50, "only {checked} comparisons");
}

#[test]
fn wrong_weight_length_is_an_error_not_a_gpu_fault() {
    let ctx = gpu();
    let face = Face::load(&data().join("SimpleMorph/glTF/SimpleMorph.gltf")).unwrap();
    let mut gpu_b = GpuBlender::new(&ctx.device, &ctx.queue, &face).unwrap();
    let mut cpu = CpuBlender::new(&face);
    let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
    assert!(matches!(
        gpu_b.blend(&[0.5]),
        Err(Error::WeightCount {
            expected: 2,
            got: 1
        })
    ));
    assert!(matches!(
        gpu_b.blend(&[0.5, f32::NAN]),
        Err(Error::BadWeight { index: 1, .. })
    ));
    assert!(matches!(
        cpu.blend(&[0.5, 0.5, 0.5]),
        Err(Error::WeightCount { .. })
    ));
    gpu_b.blend(&[0.5, 0.5]).unwrap();
    let m = gpu_b.read_back().unwrap();
    assert!(pollster::block_on(scope.pop()).is_none());
    assert_eq!(m.positions[2], [0.5, 1.5, 0.0]);
}

#[test]
fn dense_path_agrees_with_sparse() {
    let ctx = gpu();
    let face = Face::load(&ict_face()).unwrap();
    let mut dense =
        kuchipaku_morph::dense::DenseGpuBlender::new(&ctx.device, &ctx.queue, &face).unwrap();
    let mut cpu = CpuBlender::new(&face);
    for w in weight_sets(face.targets.len(), 3).iter().skip(2) {
        dense.blend(w).unwrap();
        let d = dense.read_back().unwrap();
        let c = cpu.blend(w).unwrap();
        assert_close(
            "dense positions",
            &d.positions,
            &c.positions,
            face.bounds.extent(),
        );
        assert_close("dense normals", &d.normals, &c.normals, 1.0);
    }
}

#[test]
fn control_points_gpu_matches_cpu_and_moves_only_the_region() {
    use kuchipaku_morph::{Character, ControlRig, GpuControl, compose};
    let ctx = gpu();
    let face = Face::load(&ict_face()).unwrap();
    let ch = Character::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../assets/face/ict_face_arkit.mapping.json"),
    )
    .unwrap();
    // The lips: the mouth shapes' targets without jawOpen (which moves the whole jaw and chin).
    let lips: Vec<usize> = ch
        .mouth_targets()
        .iter()
        .filter(|n| **n != "jawOpen")
        .filter_map(|n| face.target_index(n))
        .collect();
    let rig = ControlRig::from_region(&face, &lips, 12, 0.6).unwrap();
    eprintln!(
        "rig: radius {} m, {} of {} vertices influenced",
        rig.radius,
        rig.influenced_vertices(),
        face.vertex_count()
    );
    assert_eq!(rig.points.len(), 12);
    assert!(
        rig.influenced_vertices() > 50 && rig.influenced_vertices() < face.vertex_count() / 2,
        "{}",
        rig.influenced_vertices()
    );
    let shapes: Vec<String> = ["a", "o"].map(String::from).to_vec();
    let w = compose::target_weights(
        &ch,
        face.target_names(),
        &shapes,
        &[1.0, 0.0],
        1.0,
        &[],
        &Default::default(),
    );
    let mut offsets = vec![[0.0f32; 3]; 12];
    offsets[0] = [0.0, 0.004, 0.002];
    offsets[5] = [-0.003, 0.0, 0.001];
    let mut gpu_b = GpuBlender::new(&ctx.device, &ctx.queue, &face).unwrap();
    let mut ctl = GpuControl::new(&ctx.device, &ctx.queue, &rig, &gpu_b).unwrap();
    ctl.blend(&mut gpu_b, &w, &offsets).unwrap();
    // Twice: offsets must not accumulate across frames.
    ctl.blend(&mut gpu_b, &w, &offsets).unwrap();
    let g = gpu_b.read_back().unwrap();
    let mut cpu = CpuBlender::new(&face);
    let plain = cpu.blend(&w).unwrap().clone();
    let mut c = plain.clone();
    rig.apply(&mut c, &offsets).unwrap();
    assert_close(
        "control positions",
        &g.positions,
        &c.positions,
        face.bounds.extent(),
    );
    let moved = c
        .positions
        .iter()
        .zip(&plain.positions)
        .filter(|(a, b)| a != b)
        .count();
    assert!(moved > 10 && moved <= rig.influenced_vertices(), "{moved}");
    // The handle moves by its own offset (weights ≤ 1) and the point follows ΔC.
    let pts = rig.point_positions(&plain, &offsets);
    assert_eq!(
        pts[0][1],
        plain.positions[rig.points[0].vertex as usize][1] + 0.004
    );
    assert!(ctl.blend(&mut gpu_b, &w, &offsets[..3]).is_err());
}
