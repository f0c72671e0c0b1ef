//! The acoustic-model readers: the bundled Julius binhmm, its MMF round trip, synthetic binhmm
//! files for the header variants, and bad input (truncations, flips, random bytes).

use std::path::Path;

use kuchipaku_analysis::Error;
use kuchipaku_analysis::am::model::{AcousticModel, ParamKind};
use kuchipaku_analysis::am::{binhmm, mmf, triphone};
use proptest::prelude::*;

const PHONES: &str = "N a a: b by ch d dy e e: f g gy h hy i i: j k ky m my n ny o o: p py q r ry s sh silB silE sp t ts u u: w y z";

fn model() -> &'static AcousticModel {
    binhmm::bundled().expect("bundled model")
}

#[test]
fn bundled_model_summary() {
    let m = model();
    let mut names: Vec<&str> = m.hmms.iter().map(|h| h.name.as_str()).collect();
    names.sort_unstable();
    let mut want: Vec<&str> = PHONES.split(' ').collect();
    want.sort_unstable();
    assert_eq!(names, want);
    assert_eq!(m.hmms.len(), 43);
    // The original definition order (Julius stores it reversed): N a b d … first, ts last.
    assert_eq!(m.hmms[0].name, "N");
    assert_eq!(m.hmms[1].name, "a");
    assert_eq!(m.hmms[42].name, "ts");

    let c = &m.conditions;
    assert_eq!(c.vec_size, 25);
    assert_eq!(
        c.kind,
        ParamKind {
            base: ParamKind::MFCC,
            energy: true,
            no_abs_energy: true,
            delta: true,
            accel: false,
            cmn: true,
            c0: false
        }
    );
    assert_eq!(mmf::kind_name(c.kind), "MFCC_E_N_D_Z");
    // The file is version 1 (no embedded analysis parameters): Julius's defaults.
    assert_eq!((c.sample_rate, c.shift, c.window), (16_000, 160, 400));
    assert_eq!((c.cepstra, c.fbank, c.lifter), (12, 24, 22));

    // 129 distinct states, three per HMM, none shared, in order.
    assert_eq!(m.states.len(), 129);
    let mut used = vec![0; m.states.len()];
    for (i, h) in m.hmms.iter().enumerate() {
        assert_eq!(h.states, vec![3 * i, 3 * i + 1, 3 * i + 2], "{}", h.name);
        assert_eq!(h.trans.n, 5);
        for &s in &h.states {
            used[s] += 1;
        }
        // Left to right, no skips: entry → 1, self loops and forward arcs only.
        for from in 0..5 {
            for to in 0..5 {
                let arc = h.trans.get(from, to) > f32::NEG_INFINITY;
                let allowed = (from == 0 && to == 1)
                    || (1..=3).contains(&from) && (to == from || to == from + 1);
                assert_eq!(arc, allowed, "{} {from}->{to}", h.name);
            }
        }
        for from in 0..4 {
            let sum: f32 = (0..5).map(|to| h.trans.get(from, to).exp()).sum();
            assert!((sum - 1.0).abs() < 1e-4, "{} row {from}: {sum}", h.name);
        }
    }
    assert!(used.iter().all(|&u| u == 1));
    for (s, st) in m.states.iter().enumerate() {
        assert_eq!(st.mixtures.len(), 16, "state {s}");
        assert_eq!(st.name, None);
        let w: f32 = st.log_weights.iter().map(|l| l.exp()).sum();
        // HTK floors small weights: the sums are 0.9984 to 1.00002.
        assert!((w - 1.0).abs() < 2e-3, "state {s}: {w}");
        for g in st.mixtures.iter() {
            // The stored gconst agrees with the variances.
            let want = -0.5
                * (25.0 * (2.0 * std::f64::consts::PI).ln()
                    - g.inv_var.iter().map(|&iv| f64::from(iv).ln()).sum::<f64>());
            assert!(
                (f64::from(g.gconst) - want).abs() < 1e-3,
                "{} vs {want}",
                g.gconst
            );
        }
    }
    // sp has three emitting states like every other model, and no skip arc.
    let sp = m.hmm("sp").unwrap();
    assert_eq!(sp.states.len(), 3);
    assert_eq!(sp.trans.get(0, 4), f32::NEG_INFINITY);
    let p = |h: &str, a: usize, b: usize| m.hmm(h).unwrap().trans.get(a, b).exp();
    assert!((p("sp", 1, 1) - 0.906).abs() < 1e-3);
    assert!((p("silB", 1, 1) - 0.947).abs() < 1e-3);
    assert!((p("silE", 3, 4) - 0.053).abs() < 1e-3);
    assert_eq!(m.hmm_index("silE"), Some(28));
}

#[test]
fn bundled_is_parsed_once() {
    let a = binhmm::bundled().unwrap();
    let b = binhmm::bundled().unwrap();
    assert!(std::ptr::eq(a, b));
    // And equals a fresh parse of the same bytes.
    let fresh = binhmm::read_binhmm(binhmm::bundled_bytes(), Path::new("m")).unwrap();
    assert_eq!(&fresh, a);
}

#[test]
fn likelihood_peaks_near_the_means() {
    let m = model();
    for st in m.states.iter().step_by(7) {
        let own = st.log_likelihood(&st.mixtures[0].mean);
        assert!(own.is_finite());
        let far: Vec<f32> = st.mixtures[0].mean.iter().map(|v| v + 30.0).collect();
        let l_far = st.log_likelihood(&far);
        assert!(own > l_far + 100.0, "{own} vs {l_far}");
    }
    // A vowel's states prefer their own means to another vowel's.
    let a = &m.states[m.hmm("a").unwrap().states[1]];
    let i = &m.states[m.hmm("i").unwrap().states[1]];
    let x = &a.mixtures[0].mean;
    assert!(a.log_likelihood(x) > i.log_likelihood(x));
}

#[test]
fn load_from_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.binhmm");
    std::fs::write(&p, binhmm::bundled_bytes()).unwrap();
    assert_eq!(&binhmm::load(&p).unwrap(), model());
    let text = mmf::write_mmf(model());
    let q = dir.path().join("hmmdefs");
    std::fs::write(&q, &text).unwrap();
    assert_eq!(mmf::load(&q).unwrap().hmms.len(), 43);
    let missing = dir.path().join("none");
    assert!(matches!(binhmm::load(&missing), Err(Error::Io { .. })));
    std::fs::write(&q, [0xffu8, 0xfe, 0]).unwrap();
    let e = mmf::load(&q).unwrap_err().to_string();
    assert!(e.contains("not UTF-8"), "{e}");
}

fn close(a: f32, b: f32) -> bool {
    if a == b {
        return true;
    }
    (a - b).abs() <= 1e-5 * a.abs().max(b.abs())
}

fn assert_models_close(a: &AcousticModel, b: &AcousticModel) {
    assert_eq!(a.conditions, b.conditions);
    assert_eq!(a.hmms.len(), b.hmms.len());
    assert_eq!(a.states.len(), b.states.len());
    for (x, y) in a.hmms.iter().zip(&b.hmms) {
        assert_eq!(x.name, y.name);
        assert_eq!(x.states, y.states);
        assert_eq!(x.trans.name, y.trans.name);
        assert_eq!(x.trans.n, y.trans.n);
        for (p, q) in x.trans.log_a.iter().zip(&y.trans.log_a) {
            assert!(close(*p, *q), "{}: {p} vs {q}", x.name);
        }
    }
    for (s, (x, y)) in a.states.iter().zip(&b.states).enumerate() {
        assert_eq!(x.name, y.name);
        assert_eq!(x.mixtures.len(), y.mixtures.len());
        for (p, q) in x.log_weights.iter().zip(&y.log_weights) {
            assert!(close(*p, *q), "state {s}: {p} vs {q}");
        }
        for (g, h) in x.mixtures.iter().zip(y.mixtures.iter()) {
            assert!(close(g.gconst, h.gconst), "state {s}");
            for (p, q) in g
                .mean
                .iter()
                .zip(&h.mean)
                .chain(g.inv_var.iter().zip(&h.inv_var))
            {
                assert!(close(*p, *q), "state {s}: {p} vs {q}");
            }
        }
    }
}

#[test]
fn mmf_round_trip() {
    let m = model();
    let text = mmf::write_mmf(m);
    assert!(text.starts_with("~o\n<STREAMINFO> 1 25\n<VECSIZE> 25<NULLD><MFCC_E_N_D_Z><DIAGC>\n"));
    assert!(
        !text.contains("~s"),
        "the bundled states are written inline"
    );
    let back = mmf::read_mmf(&text, Path::new("hmmdefs")).unwrap();
    assert_models_close(m, &back);
    // And the text is stable.
    assert_eq!(mmf::write_mmf(&back), text);
}

#[test]
fn mmf_round_trip_with_shared_and_reordered_states() {
    let mut m = model().clone();
    // Share sp's middle state with silB's, name a state, name a transition, reverse HMMs.
    let shared = m.hmm("silB").unwrap().states[1];
    let sp = m.hmm_index("sp").unwrap();
    m.hmms[sp].states[1] = shared;
    m.states[5].name = Some("a_s4".into());
    m.hmms[3].trans.name = Some("T_b".into());
    m.hmms.reverse();
    let text = mmf::write_mmf(&m);
    assert!(text.contains("~s \"a_s4\"") && text.contains("~t \"T_b\""));
    let back = mmf::read_mmf(&text, Path::new("hmmdefs")).unwrap();
    // Written as macros in index order: the indices survive, unnamed states get names.
    for (x, y) in m.hmms.iter().zip(&back.hmms) {
        assert_eq!(x.states, y.states);
    }
    assert_eq!(back.states[5].name.as_deref(), Some("a_s4"));
    assert_eq!(back.states[0].name.as_deref(), Some("state0"));
    let mut unnamed = back.clone();
    let mut orig = m.clone();
    for s in unnamed.states.iter_mut().chain(orig.states.iter_mut()) {
        s.name = None;
    }
    assert_models_close(&orig, &unnamed);
}

#[test]
fn malformed_mmf_names_the_line() {
    let text = mmf::write_mmf(model());
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    // Spoil one number of the first vector line from line 1000 on.
    let k = (999..lines.len())
        .find(|&k| lines[k].starts_with(' '))
        .unwrap();
    let mut words: Vec<String> = lines[k].split(' ').map(str::to_string).collect();
    let pos = words.iter().position(|w| w.parse::<f64>().is_ok()).unwrap();
    words[pos] = "x1.5".into();
    lines[k] = words.join(" ");
    let bad = lines.join("\n");
    let e = mmf::read_mmf(&bad, Path::new("hmmdefs"))
        .unwrap_err()
        .to_string();
    assert!(e.starts_with(&format!("hmmdefs: line {}: ", k + 1)), "{e}");
    assert!(e.contains("`x1.5`"), "{e}");

    for (from, to, needle) in [
        (
            "<NUMMIXES> 16",
            "<NUMMIXES> 15",
            "mixture 16 is out of range",
        ),
        ("<VECSIZE> 25", "<VECSIZE> 24", "differs"),
        ("<ENDHMM>", "<ENDHM>", "expected <ENDHMM>"),
        ("~h \"a\"", "~q \"a\"", "unknown macro ~q"),
        ("<MFCC_E_N_D_Z>", "<MFCC_E_N_D_Z_C>", "not supported"),
    ] {
        let bad = text.replacen(from, to, 1);
        let e = mmf::read_mmf(&bad, Path::new("h")).unwrap_err().to_string();
        assert!(e.contains("line "), "{from}: {e}");
        assert!(e.contains(needle), "{from}: {e}");
    }
}

#[test]
fn truncations_are_errors() {
    let bytes = binhmm::bundled_bytes();
    let n = bytes.len();
    let mut lengths: Vec<usize> = (0..600).collect();
    lengths.extend((600..n).step_by(1237));
    lengths.extend(n - 200..n);
    for len in lengths {
        match binhmm::read_binhmm(&bytes[..len], Path::new("cut.binhmm")) {
            Err(Error::Model { message, .. }) => {
                assert!(!message.is_empty());
                if len > 16 {
                    assert!(message.contains("truncated"), "{len}: {message}");
                }
            }
            other => panic!("{len}: {other:?}"),
        }
    }
    // One extra byte is refused too.
    let mut long = bytes.to_vec();
    long.push(0);
    let e = binhmm::read_binhmm(&long, Path::new("x"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("unexpected bytes"), "{e}");
}

#[test]
fn structural_flips_are_errors() {
    let bytes = binhmm::bundled_bytes();
    // header, stream count, vector size, cov kind, parameter kind, tied flag, transition count,
    // first transition size.
    for (at, xor, needle) in [
        (0usize, 0x5au8, "not a Julius binary HMM"),
        (7, 0x5a, "unsupported binary HMM version"),
        (10, 0x5a, "streams"),
        (0x70, 0x5a, "vector size"),
        (0x72, 0x5a, "covariance"),
        (0x76, 0x40, "_N without"),
        (0x77, 0x5a, "tied-mixture flag"),
        (0x7c, 0x5a, "transition matrices"),
        (0x82, 0x05, "transition matrix 0"),
    ] {
        let mut b = bytes.to_vec();
        b[at] ^= xor;
        let e = binhmm::read_binhmm(&b, Path::new("f"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{at:#x}: {e}");
    }
}

#[test]
fn random_flips_never_panic() {
    let bytes = binhmm::bundled_bytes();
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    let (mut errors, mut total) = (0, 0);
    for _ in 0..150 {
        let mut b = bytes.to_vec();
        for _ in 0..1 + next() % 4 {
            let at = (next() % b.len() as u64) as usize;
            b[at] = next() as u8;
        }
        total += 1;
        if binhmm::read_binhmm(&b, Path::new("f")).is_err() {
            errors += 1;
        }
    }
    // Most bytes are float mantissas, which may change harmlessly; some flips must be caught.
    assert!(errors > 0 && errors <= total);
}

// ---- synthetic binhmm files -------------------------------------------------------------

/// A small big-endian writer for binhmm test files.
#[derive(Default)]
struct W(Vec<u8>);

impl W {
    fn s(&mut self, s: &str) -> &mut Self {
        self.0.extend_from_slice(s.as_bytes());
        self.0.push(0);
        self
    }
    fn h(&mut self, v: i16) -> &mut Self {
        self.0.extend_from_slice(&v.to_be_bytes());
        self
    }
    fn i(&mut self, v: i32) -> &mut Self {
        self.0.extend_from_slice(&v.to_be_bytes());
        self
    }
    fn u(&mut self, v: u32) -> &mut Self {
        self.0.extend_from_slice(&v.to_be_bytes());
        self
    }
    fn f(&mut self, v: f32) -> &mut Self {
        self.0.extend_from_slice(&v.to_be_bytes());
        self
    }
    fn b(&mut self, v: u8) -> &mut Self {
        self.0.push(v);
        self
    }
}

struct Synth {
    qualifiers: &'static str,
    value_version: i16,
    tied: bool,
}

/// Two-dimensional MFCC_D model with one HMM `x` of two emitting states.
fn synth(o: &Synth) -> Vec<u8> {
    let mut w = W::default();
    w.s("JBINHMMV2").s(o.qualifiers);
    let inv = o.qualifiers.contains('V');
    let mpdf = o.qualifiers.contains('M');
    if o.qualifiers.contains('P') {
        w.h(o.value_version);
        w.i(454).i(22_050).i(551).i(220); // period, rate, window, shift
        w.f(0.95).i(20).i(26).i(3).i(2); // preemph, lifter, fbank, delwin, accwin
        w.f(40.0).f(0.5).i(7000).i(100).i(1).i(0); // silfloor, escale, hi, lo, enormal, raw_e
        if o.value_version == 1 {
            w.f(2.0).f(0.5);
        }
        w.i(1); // zmeanframe
        if o.value_version >= 3 {
            w.i(1); // usepower
        }
    }
    w.h(1).h(2);
    for _ in 1..50 {
        w.h(0);
    }
    w.h(2).h(0).h(0).h(0x0106); // vec size, DIAGC, NULLD, MFCC_D
    w.b(u8::from(o.tied)).i(2);
    // One 4×4 transition matrix, log10.
    let z = -1.0e6f32;
    let l = |p: f32| p.log10();
    w.u(1).s("T").h(4);
    for row in [
        [z, 0.0, z, z],
        [z, l(0.5), l(0.5), z],
        [z, z, l(0.25), l(0.75)],
        [z, z, z, z],
    ] {
        for v in row {
            w.f(v);
        }
    }
    // Two variances.
    w.u(2);
    for var in [[1.0f32, 4.0], [0.5, 2.0]] {
        w.s("").h(2);
        for v in var {
            w.f(if inv { 1.0 / v } else { v });
        }
    }
    // Three Gaussians (gconst as HTK's).
    let gc = |var: [f32; 2]| 2.0 * (2.0 * std::f32::consts::PI).ln() + var[0].ln() + var[1].ln();
    w.u(3);
    for (mean, vid, var) in [
        ([0.0f32, 0.0], 0u32, [1.0, 4.0]),
        ([1.0, -1.0], 1, [0.5, 2.0]),
        ([3.0, 3.0], 0, [1.0, 4.0]),
    ] {
        w.s("").h(2).f(mean[0]).f(mean[1]).u(vid).f(gc(var));
    }
    if o.tied {
        // One codebook of the three Gaussians, the last entry missing.
        w.u(1).s("cb").i(4).u(0).u(1).u(2).u(99);
    }
    let pdf = |w: &mut W, second: bool| {
        if o.tied && second {
            w.h(-1)
                .u(0)
                .f(0.25f32.ln())
                .f(0.25f32.ln())
                .f(0.5f32.ln())
                .f(0.0);
        } else {
            // Two components, the second without a Gaussian (dropped).
            w.h(3)
                .u(0)
                .u(1)
                .u(77)
                .f(0.5f32.ln())
                .f(0.5f32.ln())
                .f(-1.0e6);
        }
    };
    if mpdf {
        w.u(2);
        for k in 0..2 {
            w.s(&format!("p{k}")).h(0);
            pdf(&mut w, k == 1);
        }
        w.u(2).s("s0").u(0).s("s1").u(1);
    } else {
        w.u(2);
        w.s("s0");
        pdf(&mut w, false);
        w.s("s1");
        pdf(&mut w, true);
    }
    // One HMM.
    w.u(1).s("x").h(4).u(3).u(0).u(1).u(3).u(0);
    w.0
}

#[test]
fn synthetic_v2_variants() {
    for (qualifiers, version, tied) in [
        ("", 3, false),
        ("_P", 3, false),
        ("_P", 2, false),
        ("_P", 1, false),
        ("_P_V", 3, false),
        ("_V_M", 3, false),
        ("_P_V_M", 3, true),
        ("_M", 3, true),
    ] {
        let o = Synth {
            qualifiers,
            value_version: version,
            tied,
        };
        let m = binhmm::read_binhmm(&synth(&o), Path::new("s"))
            .unwrap_or_else(|e| panic!("{qualifiers} v{version} tied {tied}: {e}"));
        let c = &m.conditions;
        assert_eq!(c.vec_size, 2);
        assert_eq!(c.cepstra, 1);
        if qualifiers.contains('P') {
            assert_eq!((c.sample_rate, c.window, c.shift), (22_050, 551, 220));
            assert_eq!(
                (c.lifter, c.fbank, c.delta_window, c.accel_window),
                (20, 26, 3, 2)
            );
            assert_eq!((c.preemph, c.sil_floor, c.escale), (0.95, 40.0, 0.5));
            assert_eq!((c.hipass, c.lopass), (Some(7000.0), Some(100.0)));
            assert!(c.enormal && !c.raw_energy && c.zmean_frame);
            assert_eq!(c.use_power, version >= 3);
        } else {
            assert_eq!(c.sample_rate, 16_000);
        }
        assert_eq!(m.hmms.len(), 1);
        let h = &m.hmms[0];
        assert_eq!((h.name.as_str(), h.states.as_slice()), ("x", &[0, 1][..]));
        assert_eq!(h.trans.name.as_deref(), Some("T"));
        assert!((h.trans.get(2, 3) - 0.75f32.ln()).abs() < 1e-6);
        assert_eq!(h.trans.get(0, 2), f32::NEG_INFINITY);
        let s0 = &m.states[0];
        assert_eq!(s0.name.as_deref(), Some("s0"));
        assert_eq!(s0.mixtures.len(), 2);
        assert_eq!(s0.mixtures[1].inv_var, vec![2.0, 0.5]);
        let want = -0.5 * (2.0 * (2.0 * std::f32::consts::PI).ln() + 0.5f32.ln() + 2f32.ln());
        assert!((s0.mixtures[1].gconst - want).abs() < 1e-5);
        let s1 = &m.states[1];
        assert_eq!(s1.mixtures.len(), if tied { 3 } else { 2 });
        if tied {
            assert_eq!(s1.mixtures[2].mean, vec![3.0, 3.0]);
            assert!((s1.log_weights[2] - 0.5f32.ln()).abs() < 1e-6);
        }
        // Round trip through MMF (the analysis conditions other than kind and size are lost).
        let back = mmf::read_mmf(&mmf::write_mmf(&m), Path::new("h")).unwrap();
        assert_eq!(back.hmms, m.hmms);
        assert_eq!(back.states.len(), 2);
    }
}

#[test]
fn synthetic_bad_values() {
    let good = synth(&Synth {
        qualifiers: "_P",
        value_version: 3,
        tied: false,
    });
    assert!(binhmm::read_binhmm(&good, Path::new("s")).is_ok());
    let find = |pat: &[u8]| good.windows(pat.len()).position(|w| w == pat).unwrap();
    let cases: Vec<(usize, Vec<u8>, &str)> = vec![
        // embedded version 4
        (find(b"_P\0") + 3, 4i16.to_be_bytes().to_vec(), "version 4"),
        // sampling rate 0 and no period
        (find(b"_P\0") + 5, vec![0; 8], "no sampling rate"),
        // NaN pre-emphasis
        (
            find(b"_P\0") + 21,
            f32::NAN.to_be_bytes().to_vec(),
            "not finite",
        ),
        // transition count far too big
        (
            find(b"T\0") - 4,
            1_000_000u32.to_be_bytes().to_vec(),
            "more than",
        ),
        // negative variance: first variance element
        (
            find(&1.0f32.to_be_bytes()),
            (-1.0f32).to_be_bytes().to_vec(),
            "variance",
        ),
        // HMM refers to state 7
        (good.len() - 12, 7u32.to_be_bytes().to_vec(), "out of range"),
        // transition matrix index 5
        (
            good.len() - 4,
            5u32.to_be_bytes().to_vec(),
            "transition matrix 5",
        ),
        // entry refers to a real state
        (good.len() - 20, 0u32.to_be_bytes().to_vec(), "entry"),
    ];
    for (at, patch, needle) in cases {
        let mut b = good.clone();
        b[at..at + patch.len()].copy_from_slice(&patch);
        let e = binhmm::read_binhmm(&b, Path::new("s"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{needle}: {e}");
    }
    // A transition row that does not sum to one.
    let mut b = good.clone();
    let at = find(&0.5f32.log10().to_be_bytes());
    b[at..at + 4].copy_from_slice(&0.9f32.log10().to_be_bytes());
    let e = binhmm::read_binhmm(&b, Path::new("s"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("sums to 1.4"), "{e}");
}

/// The triphones read from files as a user would bring their own; a missing list names its path.
#[test]
fn a_context_model_loads_from_files() {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/models");
    let ctx = triphone::ContextModel::load(
        &assets.join("hmmdefs_ptm_gid.binhmm"),
        &assets.join("logicalTri"),
    )
    .expect("triphones");
    assert_eq!(&ctx, triphone::bundled().expect("bundled"));
    let e =
        triphone::ContextModel::load(&assets.join("hmmdefs_ptm_gid.binhmm"), Path::new("no/list"))
            .unwrap_err()
            .to_string();
    assert!(e.contains("no/list"), "{e}");
}

/// The bundled list's first lines, mutated.
fn list_head() -> &'static str {
    let t = include_str!("../../../assets/models/logicalTri");
    let end = t.match_indices('\n').nth(300).map_or(t.len(), |(i, _)| i);
    &t[..end]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn mutated_hmm_lists_never_panic(
        edits in proptest::collection::vec((any::<usize>(), any::<char>()), 1..8),
        probe in "[a-zN:+-]{0,12}",
    ) {
        let model = triphone::bundled().expect("bundled").model();
        let mut t: Vec<char> = list_head().chars().collect();
        for (at, c) in edits {
            let at = at % t.len();
            t[at] = c;
        }
        let text: String = t.into_iter().collect();
        if let Ok(list) = triphone::HmmList::parse(&text, model, Path::new("l")) {
            let _ = list.get(&probe);
            let _ = list.resolve(Some(&probe), &probe, Some("a"));
        }
    }

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512), v2 in any::<bool>()) {
        let mut b = if v2 { b"JBINHMMV2\0_P_V_M\0".to_vec() } else { b"JBINHMM\n\0".to_vec() };
        b.extend_from_slice(&bytes);
        prop_assert!(binhmm::read_binhmm(&b, Path::new("r")).is_err());
        let _ = binhmm::read_binhmm(&bytes, Path::new("r"));
        if let Ok(t) = std::str::from_utf8(&bytes) {
            let _ = mmf::read_mmf(t, Path::new("r"));
        }
    }

    #[test]
    fn mutated_synthetic_models_never_panic(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>(), 0u8..3), 1..6),
        tied in any::<bool>(),
    ) {
        let mut b = synth(&Synth { qualifiers: "_P_V_M", value_version: 3, tied });
        for (at, v, op) in edits {
            if b.is_empty() { break; }
            let at = at % b.len();
            match op {
                0 => b[at] = v,
                1 => { b.remove(at); }
                _ => b.insert(at, v),
            }
        }
        let _ = binhmm::read_binhmm(&b, Path::new("m"));
    }

    #[test]
    fn mutated_mmf_never_panics(edits in proptest::collection::vec((any::<usize>(), any::<char>()), 1..6)) {
        let m = binhmm::read_binhmm(&synth(&Synth { qualifiers: "", value_version: 3, tied: false }), Path::new("s")).unwrap();
        let mut t: Vec<char> = mmf::write_mmf(&m).chars().collect();
        for (at, c) in edits {
            let at = at % t.len();
            t[at] = c;
        }
        let text: String = t.into_iter().collect();
        let _ = mmf::read_mmf(&text, Path::new("m"));
    }
}
