//! Per-frame cost of the runtime on a 52-target ARKit face: `TrackPlayer::write` (names resolved
//! once, no allocation) against `compose::target_weights` (the one-shot call, which resolves and
//! allocates every frame), with the artist's γ, one emotion and two tweaks keyed.
//!
//! `cargo bench -p kuchipaku-runtime --bench write`

use criterion::{Criterion, criterion_group, criterion_main};
use kuchipaku_runtime::morph::compose;
use kuchipaku_runtime::{Convention, Curve, Interp, Key, Lipsync, Scene, load_track};
use std::hint::black_box;
use std::path::PathBuf;

fn keyed(keys: &[(f64, f32)]) -> Curve {
    let mut c = Curve::default();
    for &(t, value) in keys {
        c.insert(Key {
            t,
            value,
            interp: Interp::Smooth,
        });
    }
    c
}

fn bench(c: &mut Criterion) {
    let assets = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let track = load_track(&assets.join("sample/spk1_s01.track.json")).expect("track");
    // ARKit's 52 names, from the bundled mapping's table.
    let names: Vec<String> = Convention::Ict
        .character(&[""; 0])
        .target_aliases
        .keys()
        .cloned()
        .collect();
    assert_eq!(names.len(), 52);
    let character = Convention::Arkit.character(&names);
    let mut scene = Scene {
        gamma: keyed(&[(0.0, 0.8), (1.0, 1.2), (2.0, 1.0)]),
        ..Scene::default()
    };
    scene
        .emotions
        .insert("joy".into(), keyed(&[(0.5, 0.0), (1.5, 0.7)]));
    scene
        .target_tweaks
        .insert("jawOpen".into(), keyed(&[(0.0, 0.0), (1.0, 0.1)]));
    scene
        .target_tweaks
        .insert("browInnerUp".into(), Curve::constant(0.2));
    let lipsync = Lipsync::new(&names, character.clone()).with_scene(scene.clone());
    let mut line = lipsync.play(track.clone()).expect("player");
    let mut out = vec![0.0f32; names.len()];
    let step = line.duration() / 997.0;

    let mut g = c.benchmark_group("52 ARKit targets, per frame");
    let mut frame = 0u32;
    g.bench_function("TrackPlayer::write", |b| {
        b.iter(|| {
            frame = (frame + 1) % 997;
            line.write(f64::from(frame) * step, &mut out)
                .expect("write");
            black_box(&out);
        });
    });
    g.bench_function("compose::target_weights (one-shot)", |b| {
        b.iter(|| {
            frame = (frame + 1) % 997;
            let t = f64::from(frame) * step;
            let tweaks = scene
                .target_tweaks
                .iter()
                .map(|(k, c)| (k.clone(), c.eval(t)))
                .collect();
            black_box(compose::target_weights(
                &character,
                &names,
                &track.shapes,
                &track.weights[track.frame_at(t)],
                scene.gamma.eval(t),
                &scene.emotions_at(t),
                &tweaks,
            ));
        });
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
