//! The timing model on hand-made alignments.

use kuchipaku_analysis::align::{Alignment, Format, Segment};
use kuchipaku_analysis::keyframes::reduce;
use kuchipaku_analysis::timing::{TimingOptions, track_from_alignment};
use kuchipaku_analysis::{CLOSED, Track};
use proptest::prelude::*;

fn al(spec: &[(&str, f64)]) -> Alignment {
    let mut t = 0.0;
    let segments = spec
        .iter()
        .enumerate()
        .map(|(i, (p, d))| {
            let s = Segment {
                start: t,
                end: t + d,
                phone: (*p).to_owned(),
                line: i + 1,
            };
            t += d;
            s
        })
        .collect();
    Alignment {
        segments,
        format: Format::Lab,
        warnings: vec![],
    }
}

fn run(a: &Alignment, fps: f64) -> Track {
    let opts = TimingOptions {
        fps,
        ..TimingOptions::default()
    };
    track_from_alignment(a, None, a.segments.last().map_or(0.0, |s| s.end), &opts).expect("track")
}

fn frames_in(t: &Track, a: f64, b: f64) -> Vec<usize> {
    (0..t.len())
        .filter(|&n| t.time(n) >= a && t.time(n) <= b)
        .collect()
}

#[test]
fn vowels_win_their_centre_and_silence_is_neutral() {
    let a = al(&[
        ("silB", 0.3),
        ("k", 0.05),
        ("a", 0.12),
        ("i", 0.1),
        ("u", 0.09),
        ("e", 0.1),
        ("o", 0.11),
        ("silE", 0.4),
    ]);
    let t = run(&a, 100.0);
    for (k, seg) in a
        .segments
        .iter()
        .enumerate()
        .filter(|(_, s)| s.phone.len() == 1 && "aiueo".contains(&s.phone))
    {
        let v = "aiueo".find(&seg.phone).expect("vowel");
        let l = seg.end - seg.start;
        for n in frames_in(&t, seg.start + 0.2 * l, seg.end - 0.2 * l) {
            let row = &t.weights[n];
            let arg = (0..5)
                .max_by(|&x, &y| row[x].total_cmp(&row[y]))
                .expect("max");
            assert_eq!(arg, v, "segment {k} `{}` frame {n}: {row:?}", seg.phone);
        }
    }
    // Deep in the silences the mouth is neutral.
    for n in frames_in(&t, 0.0, 0.1)
        .into_iter()
        .chain(frames_in(&t, 1.1, 1.27))
    {
        assert!(
            t.weights[n].iter().all(|&w| w < 0.02),
            "frame {n}: {:?}",
            t.weights[n]
        );
    }
    // Anticipation: the mouth starts moving toward /a/ before the consonant ends.
    let before = t.frame_at(0.33);
    assert!(t.weight(before, "a") > 0.1, "{:?}", t.weights[before]);
}

#[test]
fn closures_are_never_lost_at_low_fps() {
    // A 25 ms /p/ between vowels: shorter than a frame at 24 fps.
    for fps in [24.0, 25.0, 30.0, 60.0] {
        for offset in [0.0, 0.007, 0.013, 0.021, 0.033] {
            let a = al(&[
                ("silB", 0.2 + offset),
                ("a", 0.09),
                ("p", 0.025),
                ("a", 0.1),
                ("silE", 0.2),
            ]);
            let t = run(&a, fps);
            let closed = (0..t.len())
                .filter(|&n| t.weight(n, CLOSED) >= 0.999)
                .count();
            assert!(closed >= 1, "fps {fps} offset {offset}: no closed frame");
            let n = (0..t.len())
                .find(|&n| t.weight(n, CLOSED) >= 0.999)
                .expect("closed");
            assert!(
                t.weights[n][..5].iter().all(|&w| w < 0.25),
                "{:?}",
                t.weights[n]
            );
        }
    }
}

#[test]
fn n_and_q_before_labials_close_and_q_holds_otherwise() {
    let a = al(&[
        ("silB", 0.2),
        ("a", 0.1),
        ("N", 0.08),
        ("b", 0.06),
        ("a", 0.1),
        ("q", 0.08),
        ("t", 0.05),
        ("o", 0.12),
        ("silE", 0.2),
    ]);
    let t = run(&a, 100.0);
    let n_mid = t.frame_at(0.34);
    assert!(
        t.weight(n_mid, CLOSED) > 0.99,
        "N before b: {:?}",
        t.weights[n_mid]
    );
    // q before t: the /a/ is held (open-ish), not closed.
    let q_mid = t.frame_at(0.58);
    assert!(t.weight(q_mid, CLOSED) < 0.01);
    assert!(
        t.weight(q_mid, "a") > 0.2,
        "q holds the vowel: {:?}",
        t.weights[q_mid]
    );
    // N before a vowel is not a closure.
    let b = al(&[
        ("silB", 0.2),
        ("a", 0.1),
        ("N", 0.08),
        ("i", 0.1),
        ("silE", 0.2),
    ]);
    let tb = run(&b, 100.0);
    assert!(tb.weight(tb.frame_at(0.34), CLOSED) < 0.01);
}

#[test]
fn lead_moves_transitions_but_not_centres() {
    let a = al(&[("silB", 0.3), ("a", 0.2), ("o", 0.2), ("silE", 0.3)]);
    let no_lead = track_from_alignment(
        &a,
        None,
        1.0,
        &TimingOptions {
            fps: 100.0,
            lead_ms: 0.0,
            ..TimingOptions::default()
        },
    )
    .expect("t");
    let lead = run(&a, 100.0);
    // At the a|o boundary the led track is already further toward /o/.
    let n = lead.frame_at(0.495);
    assert!(lead.weight(n, "o") > no_lead.weight(n, "o") + 0.05);
    // Pure shift: the whole curve moves.
    let shifted = track_from_alignment(
        &a,
        None,
        1.0,
        &TimingOptions {
            fps: 100.0,
            lead_ms: 0.0,
            shift_ms: 50.0,
            ..TimingOptions::default()
        },
    )
    .expect("t");
    for k in 10..90 {
        assert!((shifted.weights[k][0] - no_lead.weights[k + 5][0]).abs() < 1e-4);
    }
}

#[test]
fn unknown_phones_are_neutral_and_bad_options_fail() {
    let a = al(&[("silB", 0.2), ("xx", 0.1), ("silE", 0.2)]);
    let t = run(&a, 30.0);
    assert!(t.weights.iter().flatten().all(|&w| w < 0.05));
    let bad = TimingOptions {
        fps: 0.0,
        ..TimingOptions::default()
    };
    assert!(track_from_alignment(&a, None, 0.5, &bad).is_err());
    let bad = TimingOptions {
        lead_ms: f64::NAN,
        ..TimingOptions::default()
    };
    assert!(track_from_alignment(&a, None, 0.5, &bad).is_err());
    assert!(track_from_alignment(&a, None, f64::INFINITY, &TimingOptions::default()).is_err());
}

#[test]
fn loudness_scales_openness_not_identity() {
    let a = al(&[("silB", 0.2), ("a", 0.3), ("silE", 0.2)]);
    let opts = TimingOptions {
        fps: 100.0,
        ..TimingOptions::default()
    };
    let plain = track_from_alignment(&a, None, 0.7, &opts).expect("t");
    let mut ac = Track::zeros(100.0, plain.len(), 0.7);
    for (n, l) in ac.loudness_db.iter_mut().enumerate() {
        // Loud first half of the vowel, 25 dB quieter second half.
        *l = if (20..35).contains(&n) {
            -10.0
        } else if (35..50).contains(&n) {
            -35.0
        } else {
            -80.0
        };
    }
    let t = track_from_alignment(&a, Some(&ac), 0.7, &opts).expect("t");
    assert!(t.weight(27, "a") > 0.95 * plain.weight(27, "a"));
    assert!(t.weight(44, "a") < 0.8 * plain.weight(44, "a"));
    assert!(t.weight(44, "a") > t.weight(44, "o"));
    assert_eq!(t.loudness_db[27], -10.0);
}

/// Frames whose centre lies in the central 60 % of `seg` (the scorer's "centre").
fn centre_frames(t: &Track, seg: &Segment) -> Vec<usize> {
    let d = seg.end - seg.start;
    let marg = (1.0 - 0.6) / 2.0;
    (0..t.len())
        .filter(|&n| {
            let x = t.time(n);
            x >= seg.start + marg * d && x <= seg.end - marg * d
        })
        .collect()
}

fn run_lead(a: &Alignment, fps: f64, lead_ms: f64) -> Track {
    let opts = TimingOptions {
        fps,
        lead_ms,
        ..TimingOptions::default()
    };
    track_from_alignment(a, None, a.segments.last().map_or(0.0, |s| s.end), &opts).expect("track")
}

#[test]
fn a_one_frame_vowel_between_closures_opens() {
    // m a m a: the first /a/ lasts one frame at the animation rate.
    for fps in [24.0, 30.0] {
        let frame = 1.0 / fps;
        for offset in [0.0, 0.004, 0.009, 0.013, 0.017, 0.021] {
            for lead in [0.0, 40.0] {
                let a = al(&[
                    ("silB", 0.2 + offset),
                    ("m", 0.06),
                    ("a", frame),
                    ("m", 0.06),
                    ("a", 0.1),
                    ("silE", 0.2),
                ]);
                let t = run_lead(&a, fps, lead);
                for n in centre_frames(&t, &a.segments[2]) {
                    let row = &t.weights[n];
                    assert!(
                        row[0] >= 0.3 && row[1..5].iter().all(|&w| w < row[0]),
                        "fps {fps} offset {offset} lead {lead} frame {n}: {row:?}"
                    );
                }
                for k in [1, 3] {
                    for n in centre_frames(&t, &a.segments[k]) {
                        assert!(
                            t.weights[n][..5].iter().all(|&w| w < 0.25),
                            "{:?}",
                            t.weights[n]
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn consecutive_closures_stay_shut_between_them() {
    for spec in [
        [("a", 0.1), ("m", 0.05), ("b", 0.05), ("a", 0.1)],
        [("a", 0.1), ("N", 0.06), ("m", 0.05), ("a", 0.1)],
        [("a", 0.1), ("q", 0.06), ("p", 0.05), ("a", 0.1)],
    ] {
        let mut s = vec![("silB", 0.2)];
        s.extend(spec);
        s.push(("silE", 0.2));
        let a = al(&s);
        for lead in [0.0, 40.0] {
            let t = run_lead(&a, 100.0, lead);
            // From the centre of the first closure to the centre of the second: shut.
            let (c1, c2) = (&a.segments[2], &a.segments[3]);
            let from = c1.start + 0.2 * (c1.end - c1.start);
            let to = c2.end - 0.2 * (c2.end - c2.start);
            for n in frames_in(&t, from, to) {
                assert!(
                    t.weight(n, CLOSED) > 0.999 && t.weights[n][..5].iter().all(|&w| w < 1e-3),
                    "{spec:?} lead {lead} frame {n}: {:?}",
                    t.weights[n]
                );
            }
        }
    }
}

#[test]
fn transitions_are_smooth() {
    // Between two long vowels the shape moves over tens of ms, not in one frame.
    let a = al(&[("silB", 0.3), ("a", 0.15), ("o", 0.15), ("silE", 0.3)]);
    for lead in [0.0, 40.0] {
        let t = run_lead(&a, 100.0, lead);
        for n in 1..t.len() {
            for k in 0..6 {
                let d = (t.weights[n][k] - t.weights[n - 1][k]).abs();
                assert!(d < 0.35, "lead {lead} frame {n} shape {k}: step {d}");
            }
        }
    }
    // A lip release takes more than one frame at 100 fps: some frame lies between shut and open.
    let a = al(&[
        ("silB", 0.3),
        ("a", 0.1),
        ("p", 0.08),
        ("a", 0.1),
        ("silE", 0.3),
    ]);
    let t = run_lead(&a, 100.0, 0.0);
    let b = t.frame_at(0.48);
    let between = (b.saturating_sub(3)..b + 4)
        .filter(|&n| (0.1..0.9).contains(&t.weight(n, CLOSED)))
        .count();
    assert!(between >= 1, "{:?}", &t.weights[b - 3..b + 4]);
}

#[test]
fn lead_and_shift_work_without_an_alignment() {
    use kuchipaku_analysis::pipeline::{AnalyzeOptions, analyze};
    let wav = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/sample/spk1_s01.wav"
    );
    let with = |shift_ms: f64, lead_ms: f64| {
        analyze(
            wav.as_ref(),
            &AnalyzeOptions {
                fps: 100.0,
                timing: TimingOptions {
                    shift_ms,
                    lead_ms,
                    ..TimingOptions::default()
                },
                // The acoustic track alone (no phones from the model's phone loop).
                phone_loop: false,
                ..AnalyzeOptions::default()
            },
        )
        .expect("analyze")
    };
    let base = with(0.0, 0.0);
    let shifted = with(50.0, 0.0);
    let led = with(0.0, 30.0);
    assert_eq!(led.lead_ms, 30.0);
    let mut moved = 0.0f32;
    for n in 0..base.len() - 5 {
        for k in 0..6 {
            assert!((shifted.weights[n][k] - base.weights[n + 5][k]).abs() < 1e-5);
            moved = moved.max((shifted.weights[n][k] - base.weights[n][k]).abs());
        }
        if n + 3 < base.len() {
            assert!((led.weights[n][0] - base.weights[n + 3][0]).abs() < 1e-5);
        }
    }
    assert!(moved > 0.1, "the shift changed nothing");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any alignment: weights finite in 0..1, every closure has a fully closed frame, keys hold
    /// their bound.
    #[test]
    fn weights_stay_valid(spec in prop::collection::vec((prop::sample::select(vec!["a", "i", "u", "e", "o", "m", "p", "b", "k", "s", "N", "q", "sp", "zz", "a:"]), 0.01f64..0.3), 1..30), fps in prop::sample::select(vec![24.0, 30.0, 60.0, 100.0])) {
        let spec: Vec<(&str, f64)> = spec;
        let a = al(&spec);
        let t = run(&a, fps);
        prop_assert!(t.weights.iter().flatten().all(|w| w.is_finite() && (0.0..=1.0).contains(w)));
        let closures = a.segments.iter().filter(|s| matches!(s.phone.as_str(), "m" | "p" | "b")).count();
        if closures > 0 {
            prop_assert!((0..t.len()).any(|n| t.weight(n, CLOSED) >= 0.999));
        }
        let k = reduce(&t, 0.02);
        prop_assert!(k.max_deviation(&t) <= 0.02);
    }

    /// Any alignment whose phones are at least 45 ms (so every closure holds a frame centre at
    /// 24 fps): every vowel centre frame is open on its own vowel and every closure centre frame
    /// shut, the scorer's definitions, at any fps and lead.
    #[test]
    fn centres_hold_their_shape(spec in prop::collection::vec((prop::sample::select(vec!["a", "i", "u", "e", "o", "m", "p", "b", "k", "s", "N", "q", "sp", "r", "a:"]), 0.045f64..0.3), 1..30), fps in prop::sample::select(vec![24.0, 30.0, 60.0, 100.0]), lead in prop::sample::select(vec![0.0, 40.0, 80.0])) {
        let a = al(&spec);
        let t = run_lead(&a, fps, lead);
        for seg in &a.segments {
            let v = "aiueo".find(seg.phone.trim_end_matches(':'));
            let closure = matches!(seg.phone.as_str(), "m" | "p" | "b");
            for n in centre_frames(&t, seg) {
                let row = &t.weights[n];
                if let Some(v) = v {
                    prop_assert!(row[v] >= 0.3, "{} frame {n}: {row:?}", seg.phone);
                    prop_assert!((0..5).all(|k| k == v || row[k] < row[v]), "{} frame {n}: {row:?}", seg.phone);
                }
                if closure {
                    prop_assert!(row[..5].iter().all(|&w| w < 0.25), "{} frame {n}: {row:?}", seg.phone);
                }
            }
        }
    }
}

/// An acoustic track of `dur` s at `fps` whose loudness is `db(t)`.
fn loudness(fps: f64, dur: f64, db: impl Fn(f64) -> f32) -> Track {
    let n = (dur * fps).round() as usize;
    let mut t = Track::zeros(fps, n, dur);
    for (i, l) in t.loudness_db.iter_mut().enumerate() {
        *l = db((i as f64 + 0.5) / fps);
    }
    t
}

fn run_with(a: &Alignment, acoustic: &Track, opts: &TimingOptions) -> Track {
    let dur = a.segments.last().map_or(0.0, |s| s.end);
    track_from_alignment(a, Some(acoustic), dur, opts).expect("track")
}

fn widest(row: &[f32]) -> f32 {
    row[..5].iter().copied().fold(0.0, f32::max)
}

#[test]
fn a_long_loud_consonant_keeps_the_mouth_open_and_nothing_else_changes() {
    let fps = 100.0;
    let opts = TimingOptions {
        fps,
        ..TimingOptions::default()
    };
    let off = TimingOptions {
        long_consonant_open: 0.0,
        ..opts.clone()
    };
    // /a r a/ with a 400 ms r, as a phone loop may read a loud stretch of speech.
    let a = al(&[
        ("silB", 0.2),
        ("a", 0.12),
        ("r", 0.4),
        ("a", 0.12),
        ("silE", 0.2),
    ]);
    let dur = 1.04;
    let speech = |t: f64| {
        if (0.2..0.84).contains(&t) {
            -20.0
        } else {
            -80.0
        }
    };
    let loud = loudness(fps, dur, speech);
    let on = run_with(&a, &loud, &opts);
    let without = run_with(&a, &loud, &off);
    let middle = frames_in(&on, 0.47, 0.58);
    assert!(!middle.is_empty());
    for &n in &middle {
        // Before: shut in the middle of the consonant; now open, on the vowel around it.
        assert!(
            widest(&without.weights[n]) < 0.25,
            "{:?}",
            without.weights[n]
        );
        assert!(widest(&on.weights[n]) >= 0.3, "{:?}", on.weights[n]);
        assert!(on.weight(n, "a") >= 0.3, "{:?}", on.weights[n]);
    }
    // Quiet (40 dB under the speech): not voiced speech, the mouth stays as it was.
    let quiet = loudness(fps, dur, |t| {
        if (0.32..0.72).contains(&t) {
            -60.0
        } else {
            speech(t)
        }
    });
    assert_eq!(
        run_with(&a, &quiet, &opts).weights,
        run_with(&a, &quiet, &off).weights
    );
    // A consonant of ordinary length and a long closure: unchanged.
    for long in [("k", 0.08), ("m", 0.33)] {
        let b = al(&[("silB", 0.2), ("a", 0.12), long, ("a", 0.12), ("silE", 0.2)]);
        let d = b.segments.last().map_or(0.0, |s| s.end);
        let l = loudness(fps, d, |t| {
            if (0.2..d - 0.2).contains(&t) {
                -20.0
            } else {
                -80.0
            }
        });
        assert_eq!(
            run_with(&b, &l, &opts).weights,
            run_with(&b, &l, &off).weights,
            "{long:?}"
        );
    }
}
