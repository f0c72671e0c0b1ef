//! `write` allocates nothing, counted by a global allocator over many frames, for a line from a
//! track (with the artist's curves) and for live input.
#![allow(unsafe_code)] // a counting `GlobalAlloc` is the one way to see allocations

use kuchipaku_runtime::{
    AcousticOptions, Character, Curve, Face, Interp, Key, Lipsync, Scene, StreamAnalyzer,
    load_track,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Only the measuring thread counts (the test harness allocates on its own threads).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: every call is forwarded to the system allocator unchanged; counting touches only an
// atomic and a const thread-local without a destructor, neither of which allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

fn assets() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets")
}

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

#[test]
fn write_allocates_nothing_over_many_frames() {
    let probe = allocations(|| drop(std::hint::black_box(vec![0u8; 16])));
    assert_eq!(probe, 1, "the counter sees an allocation on this thread");
    let face = Face::load(&assets().join("face/ict_face_arkit.glb")).expect("face");
    let mapping =
        Character::load(&assets().join("face/ict_face_arkit.mapping.json")).expect("mapping");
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
    // An ARKit alias of two ICT targets.
    scene
        .target_tweaks
        .insert("cheekPuff".into(), Curve::constant(0.2));
    let lipsync = Lipsync::new(face.target_names(), mapping).with_scene(scene);
    let track = load_track(&assets().join("sample/spk1_s01.track.json")).expect("track");
    let mut line = lipsync.play(track).expect("player");
    let mut weights = vec![0.0f32; line.target_count()];
    let frames = 20_000;
    let step = 1.2 * line.duration() / f64::from(frames);
    let jaw = face.target_index("jawOpen").expect("jawOpen");
    let mut widest = 0.0f32;
    let n = allocations(|| {
        for f in 0..frames {
            line.write(f64::from(f) * step - 0.1, &mut weights)
                .expect("write");
            widest = widest.max(weights[jaw]);
        }
    });
    assert_eq!(
        n, 0,
        "{n} allocations in {frames} frames of TrackPlayer::write"
    );
    assert!(widest > 0.3, "the line opens the jaw: {widest}");

    let opts = AcousticOptions {
        fps: 60.0,
        ..AcousticOptions::default()
    };
    let analyzer = StreamAnalyzer::new(16_000, opts).expect("analyser");
    let mut live = lipsync.live(analyzer).expect("live");
    let tone: Vec<f32> = (0..16_000).map(|i| 0.3 * (i as f32 * 0.05).sin()).collect();
    assert!(live.push(&tone) > 0, "a second of audio gives frames");
    let n = allocations(|| {
        for f in 0..frames {
            live.write(f64::from(f) / 60.0, &mut weights)
                .expect("write");
        }
    });
    assert_eq!(
        n, 0,
        "{n} allocations in {frames} frames of LivePlayer::write"
    );
}
