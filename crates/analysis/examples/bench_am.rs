//! Speed of the acoustic-model paths on 60 s of speech, one core: the front end, the voice's
//! warp search, forced alignment of the transcript, and the phone loop with and without its
//! triphone second opinion on the vowels and closures (median of 5 runs).
//!
//! `cargo run --release -p kuchipaku-analysis --example bench_am`
//!
//! The 60 s are the development corpus's sentences (`tests/corpus/wav`, all four speakers in
//! turn) concatenated, with their transcripts joined by pauses. A step that fails stops the
//! benchmark with its error instead of being timed.

use kuchipaku_analysis::am::aligner::{AlignOptions, align_features};
use kuchipaku_analysis::am::phoneloop::{LoopOptions, decode_features};
use kuchipaku_analysis::am::{binhmm, dereverb, kana, recognize, triphone, vtln};
use kuchipaku_analysis::audio::{Audio, read_audio};
use std::path::Path;
use std::time::Instant;

fn median_time<T>(mut f: impl FnMut() -> T) -> (f64, T) {
    let mut out = None;
    let mut v: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            out = Some(f());
            t.elapsed().as_secs_f64()
        })
        .collect();
    v.sort_by(f64::total_cmp);
    (v[2], out.expect("ran"))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/corpus/wav");
    let mut files: Vec<_> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "wav"))
        .collect();
    files.sort_by_key(|p| {
        let s = p
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .to_string();
        // s01 of every speaker, then s02 …: the speakers take turns.
        (s[5..].to_string(), s[..4].to_string())
    });
    let mut samples = Vec::new();
    let mut text = String::new();
    for f in &files {
        let a = read_audio(f)?;
        if (samples.len() + a.samples.len()) as f64 > 60.0 * f64::from(a.sample_rate) {
            break;
        }
        samples.extend(&a.samples);
        text.push_str(&std::fs::read_to_string(f.with_extension("txt"))?);
        text.push_str(" sp ");
    }
    let audio = Audio::new(samples, 16_000)?;
    let secs = audio.duration_s();
    let model = binhmm::bundled()?;
    let tr = kana::parse(&text, "bench")?;
    let words = recognize::words(&tr);

    let (t_front, feats) = median_time(|| recognize::features(model, &audio, false, false));
    let feats = feats?;
    let (t_room, _) = median_time(|| dereverb::dereverberate(&audio.samples, audio.sample_rate));
    let (t_warp, warp) = median_time(|| vtln::estimate(model, &audio.samples));
    let warp = warp?;
    let (t_align, al) = median_time(|| {
        align_features(
            model,
            &feats.data,
            feats.dim,
            secs,
            &words,
            &AlignOptions::default(),
            "bench",
        )
    });
    let al = al?;
    // The triphones are parsed once per process, before anything is timed.
    triphone::bundled()?;
    let (t_loop, lp) = median_time(|| {
        decode_features(
            model,
            &feats.data,
            feats.dim,
            secs,
            &LoopOptions::default(),
            "bench",
        )
    });
    let lp = lp?;
    let (t_search, r) = median_time(|| {
        let opts = LoopOptions {
            relabel: false,
            ..LoopOptions::default()
        };
        decode_features(model, &feats.data, feats.dim, secs, &opts, "bench")
    });
    r?;
    let (t_load, r) = median_time(|| {
        let m = binhmm::read_binhmm(
            include_bytes!("../../../assets/models/hmmdefs_ptm_gid.binhmm"),
            Path::new("bench"),
        )?;
        triphone::HmmList::parse(
            include_str!("../../../assets/models/logicalTri"),
            &m,
            Path::new("bench"),
        )
    });
    r?;
    let (t_all_align, r) =
        median_time(|| recognize::align(model, &audio, &tr, &AlignOptions::default(), "bench"));
    r?;
    let (t_all_loop, r) =
        median_time(|| recognize::recognize(model, &audio, &LoopOptions::default(), "bench"));
    r?;
    println!(
        "{secs:.1} s of speech, {} phones aligned, {} decoded, warp {warp:.2}",
        al.phones.len(),
        lp.phones.len()
    );
    println!("| step (60 s of speech, one core) | seconds | × real time |");
    println!("|---|---:|---:|");
    for (name, t) in [
        ("front end (MFCC, deltas, CMN)", t_front),
        ("dereverberation (`--dereverb`: both passes)", t_room),
        ("warp search (VTLN)", t_warp),
        ("forced alignment (search + fit check)", t_align),
        ("phone loop (search alone)", t_search),
        (
            "phone loop (search + the triphones' second opinion)",
            t_loop,
        ),
        ("align: audio → phones, all steps", t_all_align),
        ("phone loop: audio → phones, all steps", t_all_loop),
    ] {
        println!("| {name} | {t:.3} | {:.0}× |", secs / t);
    }
    println!("| reading the triphones (once a process) | {t_load:.3} | |");
    Ok(())
}
