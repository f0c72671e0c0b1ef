//! Golden renders of the ICT face at あ, お and a closure (m/b/p), and determinism.
//!
//! Tolerance: a pixel fails when any channel differs by more than 24/255; a render passes when at
//! most 0.5 % of its pixels fail and the mean absolute channel difference is ≤ 1.5/255.
//! `KUCHIPAKU_UPDATE_GOLDEN=1` rewrites the goldens; on failure `<name>.actual.png` and
//! `<name>.diff.png` are written beside the golden.

use image::{Rgba, RgbaImage};
use kuchipaku_morph::render::{Camera, RenderOptions, render_frames_with};
use kuchipaku_morph::{Character, Context, Face, compose};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn gpu() -> Context {
    Context::headless().unwrap_or_else(|e| {
        panic!("GPU tests need an adapter: {e}. Install lavapipe with `apt-get install mesa-vulkan-drivers` and run with WGPU_BACKEND=vulkan")
    })
}

struct Diff {
    failed: usize,
    mean: f64,
    image: RgbaImage,
}

fn diff(a: &RgbaImage, b: &RgbaImage) -> Diff {
    assert_eq!(a.dimensions(), b.dimensions());
    let mut failed = 0;
    let mut total = 0u64;
    let mut image = RgbaImage::new(a.width(), a.height());
    for (x, y, pa) in a.enumerate_pixels() {
        let pb = b.get_pixel(x, y);
        let d = (0..3)
            .map(|c| (i32::from(pa[c]) - i32::from(pb[c])).unsigned_abs())
            .max()
            .unwrap_or(0);
        total += (0..3)
            .map(|c| u64::from((i32::from(pa[c]) - i32::from(pb[c])).unsigned_abs()))
            .sum::<u64>();
        if d > 24 {
            failed += 1;
        }
        let v = (d * 8).min(255) as u8;
        image.put_pixel(x, y, Rgba([v, v / 3, 255 - v, 255]));
    }
    Diff {
        failed,
        mean: total as f64 / (a.width() * a.height() * 3) as f64,
        image,
    }
}

fn check_golden(name: &str, actual: &RgbaImage) {
    let dir = root().join("tests/golden");
    let golden = dir.join(format!("{name}.png"));
    if std::env::var_os("KUCHIPAKU_UPDATE_GOLDEN").is_some() || !golden.exists() {
        actual.save(&golden).unwrap();
        if std::env::var_os("KUCHIPAKU_UPDATE_GOLDEN").is_none() {
            panic!("golden {name} was missing; wrote it (commit it and re-run)");
        }
        return;
    }
    let expected = image::open(&golden).unwrap().to_rgba8();
    let d = diff(actual, &expected);
    let n = (actual.width() * actual.height()) as usize;
    if d.failed * 200 > n || d.mean > 1.5 {
        actual.save(dir.join(format!("{name}.actual.png"))).unwrap();
        d.image.save(dir.join(format!("{name}.diff.png"))).unwrap();
        panic!(
            "{name}: {} of {n} pixels differ, mean {:.3}; see tests/golden/{name}.diff.png",
            d.failed, d.mean
        );
    }
}

fn face_and_character() -> (Face, Character) {
    let face = Face::load(&root().join("../../assets/face/ict_face_arkit.glb")).unwrap();
    let character =
        Character::load(&root().join("../../assets/face/ict_face_arkit.mapping.json")).unwrap();
    assert!(character.missing_targets(face.target_names()).is_empty());
    (face, character)
}

fn mouth_camera(face: &Face, character: &Character) -> Camera {
    let mouth: Vec<usize> = character
        .mouth_targets()
        .iter()
        .filter_map(|n| face.target_index(n))
        .collect();
    // The region the mouth shapes move (lips, jaw, chin), seen whole.
    let region = face.target_bounds(&mouth, 0.3).unwrap();
    Camera::front(&region, 0.8)
}

fn shape_weights(face: &Face, character: &Character, shape: &str) -> Vec<f32> {
    let shapes: Vec<String> = kuchipaku_morph::character::MOUTH_SHAPES
        .iter()
        .map(|s| s.to_string())
        .collect();
    let alpha: Vec<f32> = shapes
        .iter()
        .map(|s| if s == shape { 1.0 } else { 0.0 })
        .collect();
    compose::target_weights(
        character,
        face.target_names(),
        &shapes,
        &alpha,
        1.0,
        &[],
        &BTreeMap::new(),
    )
}

#[test]
fn a_o_and_closure_give_three_different_mouths() {
    let ctx = gpu();
    let (face, character) = face_and_character();
    let camera = mouth_camera(&face, &character);
    let frames: Vec<Vec<f32>> = ["a", "o", "m_b_p"]
        .iter()
        .map(|s| shape_weights(&face, &character, s))
        .collect();
    let opts = RenderOptions {
        width: 256,
        height: 256,
        camera: Some(camera),
        ..RenderOptions::default()
    };
    let images = render_frames_with(&ctx, &face, &frames, &opts).unwrap();
    let cpu_images = render_frames_with(
        &ctx,
        &face,
        &frames,
        &RenderOptions {
            use_cpu: true,
            ..opts.clone()
        },
    )
    .unwrap();
    for (name, (img, cpu)) in ["face_a", "face_o", "face_m_b_p"]
        .iter()
        .zip(images.iter().zip(&cpu_images))
    {
        // The CPU twin's mesh renders the same picture.
        let d = diff(img, cpu);
        assert!(
            d.failed <= 10,
            "{name}: GPU and CPU blends render differently ({} pixels)",
            d.failed
        );
        check_golden(name, img);
    }
    let sheet = kuchipaku_morph::render::contact_sheet(&images, 3);
    assert_eq!(sheet.dimensions(), (768, 256));
    // The three mouths differ visibly from each other.
    for i in 0..3 {
        for j in i + 1..3 {
            let d = diff(&images[i], &images[j]);
            assert!(
                d.failed > 1000,
                "frames {i} and {j} look alike: {} pixels differ",
                d.failed
            );
        }
    }
    // Lit and framed: the face fills a good part of the picture and is not flat.
    let bg = images[0].get_pixel(0, 0);
    let covered = images[0].pixels().filter(|p| *p != bg).count();
    assert!(covered > 256 * 256 / 2, "face covers only {covered} pixels");
}

#[test]
fn renders_are_deterministic_and_full_face_is_framed() {
    let ctx = gpu();
    let (face, _) = face_and_character();
    let w = vec![face.default_weights.clone(); 2];
    let opts = RenderOptions {
        width: 128,
        height: 128,
        ..RenderOptions::default()
    };
    let a = render_frames_with(&ctx, &face, &w, &opts).unwrap();
    assert_eq!(a[0], a[1], "same input, different pixels");
    let bg = a[0].get_pixel(0, 0);
    // The face touches neither the left nor the right edge (it is framed, not cropped).
    for y in 0..128 {
        assert_eq!(a[0].get_pixel(0, y), bg);
        assert_eq!(a[0].get_pixel(127, y), bg);
    }
    check_golden("face_neutral_full", &a[0]);
}

/// Reads a single-sample RGBA8/BGRA8 texture back, as RGBA.
fn read_texture(ctx: &Context, texture: &wgpu::Texture) -> RgbaImage {
    let (w, h) = (texture.width(), texture.height());
    let row = (w * 4).div_ceil(256) * 256;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: u64::from(row * h),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(h),
            },
        },
        texture.size(),
    );
    ctx.queue.submit([enc.finish()]);
    buffer
        .slice(..)
        .map_async(wgpu::MapMode::Read, |r| r.unwrap());
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .unwrap();
    let data = buffer.slice(..).get_mapped_range().unwrap();
    let bgra = texture.format().remove_srgb_suffix() == wgpu::TextureFormat::Bgra8Unorm;
    let mut img = RgbaImage::new(w, h);
    for (y, line) in data.chunks(row as usize).take(h as usize).enumerate() {
        for x in 0..w as usize {
            let p = &line[x * 4..x * 4 + 4];
            let px = if bgra {
                [p[2], p[1], p[0], p[3]]
            } else {
                [p[0], p[1], p[2], p[3]]
            };
            img.put_pixel(x as u32, y as u32, Rgba(px));
        }
    }
    img
}

#[test]
fn draws_into_a_callers_texture_and_encoder_as_offscreen() {
    use kuchipaku_morph::{GpuBlender, Offscreen, Renderer};
    let ctx = gpu();
    let (face, character) = face_and_character();
    let weights = shape_weights(&face, &character, "a");
    let camera = Camera::orbit(&face.bounds, 0.4, 0.1, 1.2);
    let mut blender = GpuBlender::new(&ctx.device, &ctx.queue, &face).unwrap();
    blender.blend(&weights).unwrap();
    let expected = Offscreen::new(&ctx.device, &ctx.queue, 160, 120)
        .unwrap()
        .render(blender.geometry(), &camera)
        .unwrap();
    // A game's swapchain-like target (BGRA, sRGB) and an egui-style one (RGBA bytes with an
    // sRGB view): the same picture either way, drawn from the caller's encoder.
    for (format, view) in [
        (wgpu::TextureFormat::Bgra8UnormSrgb, None),
        (
            wgpu::TextureFormat::Rgba8Unorm,
            Some(wgpu::TextureFormat::Rgba8UnormSrgb),
        ),
    ] {
        let view_formats: Vec<_> = view.into_iter().collect();
        let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d {
                width: 160,
                height: 120,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &view_formats,
        });
        let mut renderer = Renderer::new(&ctx.device, &ctx.queue, view.unwrap_or(format));
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        renderer
            .encode(&mut enc, &texture, blender.geometry(), &camera)
            .unwrap();
        ctx.queue.submit([enc.finish()]);
        let got = read_texture(&ctx, &texture);
        let d = diff(&got, &expected);
        assert!(
            d.failed == 0 && d.mean < 0.01,
            "{format:?}: {} pixels",
            d.failed
        );
    }
    // A target the pass cannot draw into is an error, not a wgpu panic.
    let r8 = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d {
            width: 8,
            height: 8,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::R8Unorm,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    });
    let mut renderer = Renderer::new(&ctx.device, &ctx.queue, wgpu::TextureFormat::Rgba8UnormSrgb);
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    let e = renderer
        .encode(&mut enc, &r8, blender.geometry(), &camera)
        .unwrap_err();
    assert!(e.to_string().contains("R8Unorm"), "{e}");
}
