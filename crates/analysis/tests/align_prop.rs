//! Property tests for the alignment readers: written alignments read back, and no input panics.

use kuchipaku_analysis::align::{Alignment, Format, Segment, parse_alignment, write_alignment};
use proptest::prelude::*;
use std::path::Path;

fn alignment() -> impl Strategy<Value = Alignment> {
    let label = prop_oneof![
        prop::sample::select(vec!["a", "i:", "N", "silB", "sp", "AY1", "tʲ", "ə"])
            .prop_map(str::to_owned),
        "[a-zA-Z:]{1,4}",
        // Quotes, spaces and newlines: only the TextGrid and JSON writers keep these exactly.
        "[a-z\"\n ]{0,6}",
    ];
    prop::collection::vec((1u32..4000, 0u32..3, label), 1..40).prop_map(|v| {
        let mut t = 0.0f64;
        let segments = v
            .into_iter()
            .enumerate()
            .map(|(i, (d, gap, phone))| {
                // Gaps of 0 or ≥ 10 ms (smaller ones are snapped by design).
                t += f64::from(gap) * 0.01;
                let s = Segment {
                    start: t,
                    end: t + f64::from(d) * 1e-4,
                    phone,
                    line: i + 1,
                };
                t = s.end;
                s
            })
            .collect();
        Alignment {
            segments,
            format: Format::Lab,
            warnings: vec![],
        }
    })
}

fn simple(p: &str) -> bool {
    !p.is_empty() && !p.contains(char::is_whitespace)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn writers_round_trip(al in alignment()) {
        let dir = tempfile::tempdir().expect("tmp");
        // TextGrid and JSON keep any label; .lab keeps one-word labels.
        for ext in ["TextGrid", "json", "lab"] {
            let path = dir.path().join(format!("a.{ext}"));
            write_alignment(&al, &path).expect("write");
            let back = kuchipaku_analysis::align::read_alignment(&path, None).expect("read back");
            let ours: Vec<&Segment> = al.segments.iter().collect();
            // TextGrid fills gaps with empty intervals: drop those before comparing.
            let theirs: Vec<&Segment> = back
                .segments
                .iter()
                .filter(|s| ext != "TextGrid" || !s.phone.is_empty() || ours.iter().any(|o| o.start == s.start && o.phone.is_empty()))
                .collect();
            prop_assert_eq!(ours.len(), theirs.len(), "{}", ext);
            for (a, b) in ours.iter().zip(&theirs) {
                let tol = if ext == "lab" { 6e-8 } else { 1e-12 };
                prop_assert!((a.start - b.start).abs() <= tol && (a.end - b.end).abs() <= tol, "{ext}: {a:?} {b:?}");
                if ext != "lab" || simple(&a.phone) {
                    prop_assert_eq!(&a.phone, &b.phone, "{}", ext);
                }
            }
        }
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400), ext in prop::sample::select(vec!["lab", "TextGrid", "log", "mlf", "json", "tsv", "xml", "bin"])) {
        let _ = parse_alignment(&bytes, Path::new(&format!("f.{ext}")), None);
        let _ = parse_alignment(&bytes, Path::new(&format!("f.{ext}")), Some("phones"));
    }

    #[test]
    fn mutated_fixtures_never_panic(which in 0usize..6, cut in 0usize..2000, flip in any::<(usize, u8)>()) {
        let files = [
            include_bytes!("data/fixtures/textgrid/praatio_bobby_words_with_newlines.TextGrid").as_slice(),
            include_bytes!("data/fixtures/textgrid/kylebgorman_short_format.TextGrid").as_slice(),
            include_bytes!("data/fixtures/julius/segkit_sample_palign.log").as_slice(),
            include_bytes!("data/fixtures/htk/nnmnkwii_arctic_a0001_state_align_head40.lab").as_slice(),
            include_bytes!("data/fixtures/rhubarb/rhubarb_readme_hi.json").as_slice(),
            include_bytes!("data/fixtures/rhubarb/rhubarb_readme_hi.xml").as_slice(),
        ];
        let mut b = files[which].to_vec();
        b.truncate(cut.min(b.len()));
        if !b.is_empty() {
            let i = flip.0 % b.len();
            b[i] ^= flip.1;
        }
        let _ = parse_alignment(&b, Path::new("x"), None);
        // A truncated file either reads or fails with a message naming the file.
        if let Err(e) = parse_alignment(&b, Path::new("trunc.dat"), None) {
            prop_assert!(e.to_string().starts_with("trunc.dat"), "{e}");
        }
    }
}
