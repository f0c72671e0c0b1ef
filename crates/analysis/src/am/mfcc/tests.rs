use super::core::regression;
use super::*;
use std::f64::consts::PI;

fn kit() -> AnalysisConditions {
    AnalysisConditions::default()
}

fn sine(freq: f64, amp: f64, n: usize, rate: f64) -> Vec<f32> {
    (0..n)
        .map(|i| (amp * (2.0 * PI * freq * i as f64 / rate).sin()) as f32)
        .collect()
}

/// Deterministic noise in [-1, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// Speech-like test signal: a 140 Hz harmonic source through a resonance that moves between
/// "vowels" every 300 ms, with 200 ms pauses of faint noise, plus a little noise throughout.
fn babble(seconds: f64, level: f64) -> Vec<f32> {
    let rate = 16000.0;
    let n = (seconds * rate) as usize;
    let mut rng = Lcg(7);
    let formants = [
        (700.0, 1200.0),
        (300.0, 2300.0),
        (350.0, 1300.0),
        (500.0, 1900.0),
    ];
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 / rate;
        let seg = (t / 0.5) as usize;
        let in_seg = t - seg as f64 * 0.5;
        let voiced = in_seg < 0.3;
        let (f1, f2) = formants[seg % formants.len()];
        let mut v = 0.0;
        if voiced {
            for h in 1..40 {
                let f = 140.0 * h as f64;
                if f > 7800.0 {
                    break;
                }
                let g1 = 1.0 / (1.0 + ((f - f1) / 90.0).powi(2));
                let g2 = 0.5 / (1.0 + ((f - f2) / 120.0).powi(2));
                v += (g1 + g2 + 0.02) * (2.0 * PI * f * t + h as f64).sin();
            }
            v *= 0.25;
        }
        v += 0.003 * rng.next();
        out.push((v * level) as f32);
    }
    out
}

#[test]
fn kit_conditions_build_and_give_25_values() {
    let fe = Frontend::new(&kit()).unwrap();
    assert_eq!(fe.dim(), 25);
    assert_eq!(fe.layout.baselen, 13);
    assert!(fe.layout.absesup);
    assert!((fe.frame_centre_s(0) - 0.0125).abs() < 1e-12);
    assert!((fe.frame_centre_s(10) - 0.1125).abs() < 1e-12);
    assert!((fe.frame_period_s() - 0.01).abs() < 1e-12);
}

#[test]
fn frame_count_is_julius_formula() {
    let fe = Frontend::new(&kit()).unwrap();
    assert_eq!(fe.frame_count(0), 0);
    assert_eq!(fe.frame_count(399), 0);
    assert_eq!(fe.frame_count(400), 1);
    assert_eq!(fe.frame_count(559), 1);
    assert_eq!(fe.frame_count(560), 2);
    // 63517 samples (spk0_s01 after Julius's zero stripping) → 395 frames (Julius's log).
    assert_eq!(fe.frame_count(63517), 395);
    for n in [0, 100, 399, 400, 401, 560, 16000, 16321] {
        assert_eq!(fe.batch(&vec![0.01; n]).len(), fe.frame_count(n), "n = {n}");
    }
}

#[test]
fn rejects_unsupported_kinds_and_sizes() {
    let mut c = kit();
    c.kind.base = 7; // FBANK
    assert!(matches!(Frontend::new(&c), Err(Error::Parameter(_))));
    let mut c = kit();
    c.vec_size = 26;
    assert!(matches!(Frontend::new(&c), Err(Error::Parameter(_))));
    let mut c = kit();
    c.window = 0;
    c.vec_size = 25;
    assert!(Frontend::new(&c).is_err());
    let mut c = kit();
    c.kind.accel = true;
    assert!(Frontend::new(&c).is_err(), "vec_size still 25");
    c.vec_size = 38;
    assert_eq!(Frontend::new(&c).unwrap().dim(), 38);
    let mut c = kit();
    c.kind.no_abs_energy = false;
    c.vec_size = 26;
    assert_eq!(Frontend::new(&c).unwrap().dim(), 26);
}

/// Independent reference for one frame: explicit DFT, triangular filters written in Hz from
/// their mel centres, textbook DCT. Agrees with the table-driven version.
fn reference_frame(x: &[f32], c: &AnalysisConditions) -> Vec<f64> {
    let n = c.window;
    let mut s: Vec<f64> = x.iter().map(|v| f64::from(*v) * 32768.0).collect();
    for i in (1..n).rev() {
        s[i] -= f64::from(c.preemph) * s[i - 1];
    }
    s[0] *= 1.0 - f64::from(c.preemph);
    for (i, v) in s.iter_mut().enumerate() {
        *v *= 0.54 - 0.46 * (2.0 * PI * i as f64 / (n as f64 - 1.0)).cos();
    }
    let energy = s.iter().map(|v| v * v).sum::<f64>().ln();
    let nfft = 512;
    let rate = f64::from(c.sample_rate);
    let mel = |f: f64| 1127.0 * (1.0 + f / 700.0).ln();
    let mhi = mel(rate / 2.0);
    let centre = |m: usize| m as f64 / (c.fbank + 1) as f64 * mhi;
    let mut fb = vec![0.0; c.fbank];
    for k in 1..nfft / 2 {
        let (mut re, mut im) = (0.0, 0.0);
        for (i, v) in s.iter().enumerate() {
            let a = -2.0 * PI * (k * i) as f64 / nfft as f64;
            re += v * a.cos();
            im += v * a.sin();
        }
        let mag = (re * re + im * im).sqrt();
        let m = mel(k as f64 * rate / nfft as f64);
        for (j, f) in fb.iter_mut().enumerate() {
            let (lo, mid, hi) = (centre(j), centre(j + 1), centre(j + 2));
            let w = if m > lo && m <= mid {
                (m - lo) / (mid - lo)
            } else if m > mid && m < hi {
                (hi - m) / (hi - mid)
            } else {
                0.0
            };
            *f += w * mag;
        }
    }
    let fb: Vec<f64> = fb.iter().map(|v| v.max(1.0).ln()).collect();
    let nf = c.fbank as f64;
    let mut out: Vec<f64> = (1..=c.cepstra)
        .map(|i| {
            let d: f64 = fb
                .iter()
                .enumerate()
                .map(|(j, m)| m * (PI * i as f64 * (j as f64 + 0.5) / nf).cos())
                .sum();
            let lift =
                1.0 + f64::from(c.lifter) / 2.0 * (PI * i as f64 / f64::from(c.lifter)).sin();
            d * (2.0 / nf).sqrt() * lift
        })
        .collect();
    out.push(energy);
    out
}

#[test]
fn one_frame_matches_an_independent_reference() {
    let c = kit();
    let fe = Frontend::new(&c).unwrap();
    let x = babble(0.2, 0.3);
    let st = fe.statics(&x);
    for t in [0, 3, 7] {
        let r = reference_frame(&x[t * 160..t * 160 + 400], &c);
        for (d, (a, b)) in st.frame(t).iter().zip(&r).enumerate() {
            assert!(
                (f64::from(*a) - b).abs() < 1e-3 * (1.0 + b.abs()),
                "frame {t} dim {d}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn sine_energy_matches_theory_and_level_shifts_only_energy() {
    let fe = Frontend::new(&kit()).unwrap();
    let amp = 0.1;
    let x = sine(1000.0, amp, 4000, 16000.0);
    let st = fe.statics(&x);
    // Windowed, pre-emphasised sine: E ≈ ln(A² g² Σw² / 2), g = |1 − 0.97 e^{−jω}|.
    let w = 2.0 * PI * 1000.0 / 16000.0;
    let g2 = 1.0 + 0.97f64 * 0.97 - 2.0 * 0.97 * w.cos();
    let sw2: f64 = (0..400)
        .map(|i| (0.54 - 0.46 * (2.0 * PI * i as f64 / 399.0).cos()).powi(2))
        .sum();
    let a = amp * 32768.0;
    let expect = (a * a * g2 * sw2 / 2.0).ln();
    for f in st.frames() {
        assert!(
            (f64::from(f[12]) - expect).abs() < 0.02,
            "{} vs {expect}",
            f[12]
        );
    }
    // Doubling the level adds ln 4 to E and leaves every cepstrum (the DCT of a constant shift
    // of all log channels is 0 for i ≥ 1) unchanged while nothing is floored.
    let x2: Vec<f32> = x.iter().map(|v| v * 2.0).collect();
    let st2 = fe.statics(&x2);
    for (f, f2) in st.frames().zip(st2.frames()) {
        assert!((f2[12] - f[12] - 4f32.ln()).abs() < 1e-4);
        for d in 0..12 {
            assert!(
                (f2[d] - f[d]).abs() < 2e-3,
                "c{}: {} vs {}",
                d + 1,
                f[d],
                f2[d]
            );
        }
    }
    // A pure tone concentrates energy in one channel: large low-order cepstra, not flat.
    assert!(st.frame(5)[..12].iter().map(|v| v.abs()).sum::<f32>() > 10.0);
}

#[test]
fn silence_and_zeros_are_finite() {
    let fe = Frontend::new(&kit()).unwrap();
    let zeros = fe.batch(&vec![0.0; 8000]);
    assert_eq!(zeros.len(), 48);
    assert!(
        zeros.data.iter().all(|v| *v == 0.0),
        "all-zero input gives all-zero features"
    );
    let mut rng = Lcg(1);
    let faint: Vec<f32> = (0..8000).map(|_| (rng.next() * 1e-5) as f32).collect();
    let mut mixed = faint.clone();
    mixed.extend(vec![0.0; 4000]);
    mixed.extend(babble(0.5, 0.3));
    for x in [&faint, &mixed] {
        let f = fe.batch(x);
        assert!(f.data.iter().all(|v| v.is_finite()));
        let mut s = fe.stream();
        let mut g = s.push(x);
        g.append(&s.finish());
        assert!(g.data.iter().all(|v| v.is_finite()));
    }
    let bad = [f32::NAN, f32::INFINITY, 0.5, -0.5].repeat(200);
    assert!(fe.batch(&bad).data.iter().all(|v| v.is_finite()));
}

#[test]
fn regression_of_a_ramp_is_its_slope() {
    let frames: Vec<Vec<f32>> = (0..20)
        .map(|t| vec![3.0 * t as f32, -0.5 * t as f32])
        .collect();
    for t in 0..20 {
        let mut d = [0f32; 2];
        regression(|i| &frames[i], t, 19, 2, &mut d);
        if (2..18).contains(&t) {
            assert!(
                (d[0] - 3.0).abs() < 1e-5 && (d[1] + 0.5).abs() < 1e-6,
                "t {t}: {d:?}"
            );
        }
    }
    // Edges replicate the end frames: at t = 0, (1·(x1 − x0) + 2·(x2 − x0)) / 10 = 0.5·slope.
    let mut d = [0f32; 2];
    regression(|i| &frames[i], 0, 19, 2, &mut d);
    assert!((d[0] - 1.5).abs() < 1e-6);
    regression(|i| &frames[i], 19, 19, 2, &mut d);
    assert!((d[0] - 1.5).abs() < 1e-6);
}

#[test]
fn delta_energy_of_a_growing_tone_is_its_slope() {
    // Amplitude × r per sample → E grows by 2·shift·ln r per frame.
    let fe = Frontend::new(&kit()).unwrap();
    let r: f64 = 1.0002;
    let x: Vec<f32> = (0..16000)
        .map(|i| (1e-3 * r.powi(i) * (2.0 * PI * 500.0 * i as f64 / 16000.0).sin()) as f32)
        .collect();
    let f = fe.batch(&x);
    let slope = 2.0 * 160.0 * r.ln();
    for t in 5..f.len() - 5 {
        assert!(
            (f64::from(f.frame(t)[24]) - slope).abs() < 2e-3,
            "frame {t}: {}",
            f.frame(t)[24]
        );
    }
}

#[test]
fn batch_layout_deltas_and_cmn() {
    let fe = Frontend::new(&kit()).unwrap();
    let x = babble(2.0, 0.3);
    let st = fe.statics(&x);
    let f = fe.batch(&x);
    let n = f.len();
    assert_eq!(n, st.len());
    let mean = st.mean();
    for t in 0..n {
        let (s, v) = (st.frame(t), f.frame(t));
        for d in 0..12 {
            assert!((v[d] - (s[d] - mean[d])).abs() < 1e-4, "CMN of c{}", d + 1);
        }
        let mut delta = [0f32; 13];
        regression(|i| st.frame(i), t, n - 1, 2, &mut delta);
        assert_eq!(&v[12..25], &delta[..], "deltas of raw statics, E's last");
    }
    let m = f.mean();
    assert!(
        m[..12].iter().all(|v| v.abs() < 1e-4),
        "cepstral mean removed: {m:?}"
    );
}

#[test]
fn accelerations_are_deltas_of_deltas() {
    let mut c = kit();
    c.kind.accel = true;
    c.vec_size = 38;
    let fe = Frontend::new(&c).unwrap();
    let x = babble(1.0, 0.3);
    let f = fe.batch(&x);
    let n = f.len();
    let d: Vec<Vec<f32>> = f.frames().map(|v| v[12..25].to_vec()).collect();
    for t in 0..n {
        let mut a = [0f32; 13];
        regression(|i| &d[i], t, n - 1, 2, &mut a);
        assert_eq!(&f.frame(t)[25..38], &a[..]);
    }
    // The stream agrees on everything but CMN.
    let mut s = fe.stream();
    let mut g = s.push(&x);
    g.append(&s.finish());
    assert_eq!(g.len(), n);
    for t in 0..n {
        assert_eq!(&g.frame(t)[12..], &f.frame(t)[12..], "frame {t}");
    }
}

#[test]
fn energy_normalisation() {
    let mut c = kit();
    c.enormal = true;
    c.kind.no_abs_energy = false;
    c.vec_size = 26;
    let fe = Frontend::new(&c).unwrap();
    let f = fe.batch(&babble(1.5, 0.3));
    let e: Vec<f32> = f.frames().map(|v| v[12]).collect();
    let max = e.iter().copied().fold(f32::MIN, f32::max);
    let min = e.iter().copied().fold(f32::MAX, f32::min);
    assert!((max - 1.0).abs() < 1e-6);
    assert!(min >= 1.0 - 50.0 * std::f32::consts::LN_10 / 10.0 - 1e-4);
}

#[test]
fn stream_matches_batch_except_cmn_and_cmn_converges() {
    let fe = Frontend::new(&kit()).unwrap();
    let x = babble(6.0, 0.3);
    let b = fe.batch(&x);
    for chunk in [1usize, 7, 160, 399, 400, 1000, 100_000] {
        let mut s = fe.stream();
        let mut g = Features::new(25);
        for c in x.chunks(chunk) {
            let got = s.push(c);
            g.append(&got);
            // Bounded delay: never more than the delta window plus one window behind.
            let have = fe.frame_count((s.frames_out() + 3) * 160 + 400);
            assert!(g.len() <= have);
        }
        g.append(&s.finish());
        assert_eq!(g.len(), b.len(), "chunk {chunk}");
        for t in 0..b.len() {
            assert_eq!(
                &g.frame(t)[12..],
                &b.frame(t)[12..],
                "chunk {chunk}, frame {t}"
            );
        }
    }
    // The delay: after pushing n samples, frames up to frame_count(n) − 1 − delta_window are out.
    let mut s = fe.stream();
    let got = s.push(&x[..16000]);
    assert_eq!(got.len(), fe.frame_count(16000) - 2);

    // CMN: MAP estimate from the prior, approaching the utterance mean.
    let mut s = fe
        .stream()
        .with_cmn_prior(Some(vec![0.0; 12]), DEFAULT_CMN_WEIGHT);
    let mut g = s.push(&x);
    g.append(&s.finish());
    let err = |range: std::ops::Range<usize>| -> f32 {
        let mut e = 0.0;
        for t in range.clone() {
            for d in 0..12 {
                e += (g.frame(t)[d] - b.frame(t)[d]).abs();
            }
        }
        e / (12 * range.len()) as f32
    };
    let (early, late) = (err(0..100), err(b.len() - 100..b.len()));
    eprintln!("zero prior: early {early}, late {late}");
    assert!(late < 0.25 * early, "early {early}, late {late}");
    // The MAP mean at frame t is off by w/(t + 1 + w) of (mean − prior), plus the drift of
    // the running sum: with 600 frames and w = 100, about 1/7 of the mean's size.
    let m_abs = fe.cepstral_mean(&x).iter().map(|v| v.abs()).sum::<f32>() / 12.0;
    assert!(late < 0.3 * m_abs, "late {late}, mean size {m_abs}");
    // After the utterance the prior is that utterance's mean: a second pass starts close.
    let mean = b.mean();
    let prior = s.cmn_prior().unwrap().to_vec();
    let stat_mean = fe.cepstral_mean(&x);
    for d in 0..12 {
        assert!((prior[d] - stat_mean[d]).abs() < 1e-3);
        assert!(mean[d].abs() < 1e-4);
    }
    let mut g2 = s.push(&x);
    g2.append(&s.finish());
    let mut e2 = 0.0;
    for t in 0..100 {
        for d in 0..12 {
            e2 += (g2.frame(t)[d] - b.frame(t)[d]).abs();
        }
    }
    eprintln!("own mean as prior: early {}", e2 / 1200.0);
    assert!(e2 / 1200.0 < 0.4 * early);
}

#[test]
fn stream_without_prior_is_a_running_mean() {
    let fe = Frontend::new(&kit()).unwrap();
    let x = babble(1.0, 0.3);
    let st = fe.statics(&x);
    let mut s = fe.stream().with_cmn_prior(None, 0.0).with_cmn_update(false);
    let mut g = s.push(&x);
    g.append(&s.finish());
    assert!(
        g.frame(0)[..12].iter().all(|v| v.abs() < 1e-6),
        "first frame minus itself"
    );
    let t = 50;
    for d in 0..12 {
        let m: f32 = (0..=t).map(|i| st.frame(i)[d]).sum::<f32>() / (t + 1) as f32;
        assert!((g.frame(t)[d] - (st.frame(t)[d] - m)).abs() < 1e-4);
    }
    assert!(s.cmn_prior().is_none(), "no update");
}

#[test]
fn level_gain_brings_p95_to_minus_20_dbfs() {
    let x = sine(440.0, 0.5, 16000, 16000.0);
    let g = level_gain(&x);
    let expect = 0.1 / (0.5 / 2f64.sqrt());
    assert!((f64::from(g) - expect).abs() < 1e-3 * expect, "{g}");
    assert_eq!(level_gain(&[]), 1.0);
    assert_eq!(level_gain(&[0.0; 1000]), 1.0);
    // Loud frames dominate: a quiet half does not change the gain much.
    let mut y = sine(440.0, 0.01, 16000, 16000.0);
    y.extend(&x);
    assert!((level_gain(&y) / g - 1.0).abs() < 0.01);
}

#[test]
fn features_resample_to_the_model_rate() {
    let x = babble(1.0, 0.3);
    let a16 = Audio::new(x.clone(), 16000).unwrap();
    let a48 = a16.resampled(48000).unwrap();
    let f16 = features(&kit(), &a16).unwrap();
    let f48 = features(&kit(), &a48).unwrap();
    assert!((f16.len() as i64 - f48.len() as i64).abs() <= 1);
    // Same features up to the resampler's small errors, in the voiced frames.
    let st = Frontend::new(&kit()).unwrap().statics(&x);
    let mut n = 0;
    let mut err = 0.0;
    for t in 0..f16.len().min(f48.len()) {
        if st.frame(t)[12] > 15.0 {
            for d in 0..25 {
                err += (f16.frame(t)[d] - f48.frame(t)[d]).abs();
            }
            n += 25;
        }
    }
    assert!(
        n > 0 && err / (n as f32) < 0.1,
        "mean abs diff {}",
        err / n as f32
    );
}

#[test]
fn quiet_input_differs_only_where_the_floor_bites() {
    let fe = Frontend::new(&kit()).unwrap();
    let x = babble(2.0, 0.3);
    let q: Vec<f32> = x.iter().map(|v| v * 0.01).collect();
    let (a, b) = (fe.statics(&x), fe.statics(&q));
    let mut worst_loud = 0f32;
    for t in 0..a.len() {
        let de = a.frame(t)[12] - b.frame(t)[12];
        if a.frame(t)[12] > 20.0 {
            assert!((de - 2.0 * 100f32.ln()).abs() < 1e-3);
            for d in 0..12 {
                worst_loud = worst_loud.max((a.frame(t)[d] - b.frame(t)[d]).abs());
            }
        }
    }
    assert!(
        worst_loud < 0.5,
        "voiced frames at −40 dB: cepstra move by {worst_loud}"
    );
}

#[test]
fn kit_stream_starts_from_the_corpus_prior() {
    let fe = Frontend::new(&kit()).unwrap();
    let s = fe.stream();
    assert_eq!(s.cmn_prior(), Some(&stream::KIT_CMN_PRIOR[..]));
    // First frame: static − (static + w·prior) / (1 + w).
    let x = babble(0.5, 0.3);
    let st = fe.statics(&x);
    let mut s = fe.stream();
    let mut g = s.push(&x);
    g.append(&s.finish());
    let w = DEFAULT_CMN_WEIGHT;
    for d in 0..12 {
        let m = (st.frame(0)[d] + w * stream::KIT_CMN_PRIOR[d]) / (1.0 + w);
        assert!((g.frame(0)[d] - (st.frame(0)[d] - m)).abs() < 1e-4);
    }
    // Other conditions have no built-in prior.
    let mut c = kit();
    c.fbank = 20;
    assert!(Frontend::new(&c).unwrap().stream().cmn_prior().is_none());
}
