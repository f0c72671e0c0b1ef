//! Throughput on 60 s of speech (the sample sentences concatenated, looped): `analyze` at 60 fps
//! and `formants` at a 10 ms step. One thread.
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kuchipaku_analysis::acoustic::{AcousticOptions, analyze_acoustic};
use kuchipaku_analysis::audio::{Audio, read_audio};
use kuchipaku_analysis::formant::{FormantOptions, analyze_formants};
use std::path::Path;

fn speech_60s() -> Audio {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/sample");
    let mut s = Vec::new();
    for f in ["spk1_s01.wav", "spk1_s05.wav"] {
        s.extend(read_audio(&dir.join(f)).expect("sample audio").samples);
    }
    let one = s.clone();
    while s.len() < 60 * 16000 {
        s.extend_from_slice(&one);
    }
    s.truncate(60 * 16000);
    Audio::new(s, 16000).expect("audio")
}

fn bench(c: &mut Criterion) {
    let audio = speech_60s();
    let mut g = c.benchmark_group("60s_speech");
    g.sample_size(10);
    g.throughput(Throughput::Elements(60));
    let opts = AcousticOptions {
        fps: 60.0,
        ..Default::default()
    };
    g.bench_function("analyze_60fps", |b| {
        b.iter(|| analyze_acoustic(&audio, &opts).expect("analyze"))
    });
    let fo = FormantOptions::default();
    g.bench_function("formants_10ms", |b| {
        b.iter(|| analyze_formants(&audio, &fo).expect("formants"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
