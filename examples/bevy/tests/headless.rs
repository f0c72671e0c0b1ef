//! The headless app loads the bundled face's glTF scene through Bevy and the morph-weights
//! system moves its `MorphWeights` with the sample line.

use kuchipaku_example_bevy::{Options, Recorded, app, headless};

#[test]
fn the_bundled_face_says_the_sample_line() {
    let frames = 90;
    let mut app = app(&Options {
        frames: Some(frames),
        ..Options::default()
    })
    .unwrap();
    assert!(headless::run(&mut app).is_success());

    let recorded = app.world().resource::<Recorded>();
    assert_eq!(recorded.frames.len(), frames as usize);
    assert_eq!(recorded.names.len(), 55, "the bundled face's targets");
    // The stepped clock: 1/60 s a frame from the moment the face appeared.
    for (n, (t, _)) in recorded.frames.iter().enumerate() {
        assert!((t - n as f64 / 60.0).abs() < 1e-9, "frame {n} at {t} s");
    }
    let jaw = recorded.names.iter().position(|n| n == "jawOpen").unwrap();
    let opening: Vec<f32> = recorded.frames.iter().map(|(_, w)| w[jaw]).collect();
    let (lo, hi) = opening
        .iter()
        .fold((f32::MAX, f32::MIN), |(lo, hi), &w| (lo.min(w), hi.max(w)));
    assert!(
        hi - lo > 0.1,
        "the jaw moves in 1.5 s of speech: {lo}..{hi}"
    );
    let changed = recorded
        .frames
        .windows(2)
        .filter(|p| p[0].1 != p[1].1)
        .count();
    assert!(
        changed > 10,
        "weights change from frame to frame ({changed} of {frames})"
    );
}
