//! Every fixture in tests/data/fixtures reads, and round-trips through each writer.

use kuchipaku_analysis::align::{
    Alignment, Format, parse_alignment, read_alignment, write_alignment,
};
use std::path::{Path, PathBuf};

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/fixtures")
        .join(rel)
}

fn read(rel: &str) -> Alignment {
    read_alignment(&fixture(rel), None).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn phones(al: &Alignment) -> Vec<&str> {
    al.segments.iter().map(|s| s.phone.as_str()).collect()
}

fn same_segments(a: &Alignment, b: &Alignment, tol: f64) {
    assert_eq!(a.segments.len(), b.segments.len());
    for (x, y) in a.segments.iter().zip(&b.segments) {
        assert!((x.start - y.start).abs() <= tol, "{x:?} vs {y:?}");
        assert!((x.end - y.end).abs() <= tol, "{x:?} vs {y:?}");
        assert_eq!(x.phone, y.phone);
    }
}

#[test]
fn julius_lab_palign_and_fork_agree() {
    let lab = read("julius/segkit_sample.lab");
    assert_eq!(lab.format, Format::Lab);
    assert_eq!(
        phones(&lab).join(" "),
        "silB ky o: w a i i t e N k i d a silE"
    );
    assert_eq!(lab.segments[0].start, 0.0);
    assert!((lab.segments[0].end - 0.2425).abs() < 1e-12);
    assert!((lab.segments.last().expect("last").end - 2.0525).abs() < 1e-12);
    let log = read("julius/segkit_sample_palign.log");
    assert_eq!(log.format, Format::JuliusPalign);
    same_segments(&lab, &log, 1e-9);
    assert_eq!(log.segments[1].line, 256, "row line of `[ 23 31] ky`");
    let tab = read("julius/segkit_sample_fork_tab4.lab");
    same_segments(&lab, &tab, 1e-4);
}

#[test]
fn htk_mono_fullcontext_and_states() {
    let mono = read("htk/nnmnkwii_p225_001_mono.lab");
    assert_eq!(mono.format, Format::Htk);
    assert_eq!(
        &phones(&mono)[..3],
        ["pau", "pau", "p"],
        "repeated pau kept"
    );
    assert!((mono.segments[1].end - 0.285).abs() < 1e-12);
    assert!(
        mono.segments.iter().any(|s| s.end == 1.3099999),
        "odd time kept exactly"
    );

    let full = read("htk/nnmnkwii_arctic_a0009_fullcontext.lab");
    assert_eq!(&phones(&full)[..4], ["sil", "hh", "iy", "t"]);
    assert!((full.segments[1].start - 0.13).abs() < 1e-12);

    let st = read("htk/nnmnkwii_arctic_a0001_state_align_head40.lab");
    // 40 state rows, 5 per phone.
    assert_eq!(st.segments.len(), 8, "{:?}", phones(&st));
    assert_eq!(st.segments[0].phone, "sil");
    assert!((st.segments[0].end - 0.205).abs() < 1e-12);
    assert_eq!(st.segments[1].line, 6);
}

#[test]
fn textgrids_in_every_form() {
    let long = read("textgrid/kylebgorman_long_format.TextGrid");
    assert_eq!(long.format, Format::TextGrid);
    assert_eq!(long.segments.len(), 104, "tier \"phone\" picked by name");
    assert!((long.segments[0].start - 1358.8925).abs() < 1e-9);
    assert_eq!(long.segments[2].phone, "AY1");
    let short = read("textgrid/kylebgorman_short_format.TextGrid");
    same_segments(&long, &short, 0.0);

    let mary = read("textgrid/praatio_mary.TextGrid");
    let mary0 = read("textgrid/praatio_mary_with_negative_zero.TextGrid");
    same_segments(&mary, &mary0, 1e-12);
    assert!(mary.segments.iter().any(|s| s.phone.contains('ə')));

    let bobby = read_alignment(
        &fixture("textgrid/praatio_bobby_words_with_newlines.TextGrid"),
        Some("\"word\""),
    )
    .expect("tier \"word\" with its quotes");
    assert_eq!(bobby.segments[1].phone, "\"\"\"BOBBY\"\"\"\nNoun");
    assert_eq!(bobby.segments[2].phone, "RIPPED\nVerb");
    let bobby_long = read_alignment(
        &fixture("textgrid/praatio_bobby_words_with_newlines_longfile.TextGrid"),
        Some("\"word\""),
    )
    .expect("long form");
    same_segments(&bobby, &bobby_long, 1e-12);

    let de = read_alignment(
        &fixture("textgrid/textgridde_short.TextGrid"),
        Some("Kelly"),
    )
    .expect("Kelly");
    assert_eq!(de.segments.len(), 1);
    assert_eq!(de.segments[0].phone, "");
    let point = read_alignment(&fixture("textgrid/textgridde_short.TextGrid"), Some("Bell"))
        .expect_err("point tier");
    assert!(point.to_string().contains("point tier"), "{point}");

    let mfa = read("mfa/mfa_michael_words_phones_ipa.TextGrid");
    assert!(phones(&mfa).contains(&"tʲ"), "{:?}", phones(&mfa));
    let words = read_alignment(
        &fixture("mfa/mfa_michael_words_phones_ipa.TextGrid"),
        Some("words"),
    )
    .expect("words");
    assert!(words.segments.len() < mfa.segments.len());
    let input = read("mfa/mfa_input_short_utterance.TextGrid");
    assert_eq!(input.segments.len(), 1);

    let missing = read_alignment(
        &fixture("mfa/mfa_michael_words_phones_ipa.TextGrid"),
        Some("nope"),
    )
    .expect_err("missing tier");
    let msg = missing.to_string();
    assert!(
        msg.contains("mfa_michael") && msg.contains("\"phones\""),
        "{msg}"
    );
}

#[test]
fn utf16_and_cr_textgrids() {
    let path = fixture("textgrid/praatio_mary.TextGrid");
    let text = std::fs::read_to_string(&path).expect("utf8 fixture");
    let base = read_alignment(&path, None).expect("mary");
    for le in [true, false] {
        let mut bytes = if le {
            vec![0xFF, 0xFE]
        } else {
            vec![0xFE, 0xFF]
        };
        for u in text.encode_utf16() {
            bytes.extend(if le { u.to_le_bytes() } else { u.to_be_bytes() });
        }
        let al = parse_alignment(&bytes, Path::new("mary16.TextGrid"), None).expect("utf16");
        assert_eq!(al.segments, base.segments);
    }
    let cr = text.replace("\r\n", "\r");
    let al = parse_alignment(cr.as_bytes(), Path::new("cr.TextGrid"), None).expect("cr");
    assert_eq!(al.segments, base.segments, "line numbers too");
}

#[test]
fn rhubarb_three_formats_agree() {
    let tsv = read("rhubarb/rhubarb_readme_hi.tsv");
    assert_eq!(tsv.format, Format::RhubarbTsv);
    assert_eq!(
        phones(&tsv),
        ["X", "D", "C", "B", "X"],
        "sentinel closes, is no cue"
    );
    let json = read("rhubarb/rhubarb_readme_hi.json");
    let xml = read("rhubarb/rhubarb_readme_hi.xml");
    same_segments(&tsv, &json, 1e-12);
    same_segments(&tsv, &xml, 1e-12);
    assert_eq!(json.segments[1].line, 8);
    assert_eq!(xml.segments[1].line, 9);
}

const ALL: &[&str] = &[
    "julius/segkit_sample.lab",
    "julius/segkit_sample_fork_tab4.lab",
    "julius/segkit_sample_palign.log",
    "htk/nnmnkwii_p225_001_mono.lab",
    "htk/nnmnkwii_arctic_a0009_fullcontext.lab",
    "htk/nnmnkwii_arctic_a0001_state_align_head40.lab",
    "textgrid/kylebgorman_long_format.TextGrid",
    "textgrid/kylebgorman_short_format.TextGrid",
    "textgrid/praatio_mary.TextGrid",
    "textgrid/praatio_mary_with_negative_zero.TextGrid",
    "textgrid/praatio_bobby_words_with_newlines.TextGrid",
    "textgrid/praatio_bobby_words_with_newlines_longfile.TextGrid",
    "textgrid/textgridde_short.TextGrid",
    "mfa/mfa_michael_words_phones_ipa.TextGrid",
    "mfa/mfa_input_short_utterance.TextGrid",
    "rhubarb/rhubarb_readme_hi.tsv",
    "rhubarb/rhubarb_readme_hi.json",
    "rhubarb/rhubarb_readme_hi.xml",
];

#[test]
fn every_fixture_reads_and_round_trips() {
    let dir = tempfile::tempdir().expect("tempdir");
    for rel in ALL {
        let al = read(rel);
        assert!(!al.segments.is_empty(), "{rel}");
        for ext in ["lab", "TextGrid", "json"] {
            let out = dir.path().join(format!("out.{ext}"));
            write_alignment(&al, &out).unwrap_or_else(|e| panic!("{rel} → {ext}: {e}"));
            let back = read_alignment(&out, None).unwrap_or_else(|e| panic!("{rel} → {ext}: {e}"));
            // .lab keeps 7 decimals and joins multi-line labels; TextGrid is exact; serde_json
            // may read a float back one ulp off.
            let tol = match ext {
                "lab" => 5e-8,
                "json" => 1e-12,
                _ => 0.0,
            };
            assert_eq!(back.segments.len(), al.segments.len(), "{rel} → {ext}");
            for (x, y) in al.segments.iter().zip(&back.segments) {
                assert!(
                    (x.start - y.start).abs() <= tol && (x.end - y.end).abs() <= tol,
                    "{rel} → {ext}: {x:?} {y:?}"
                );
                if ext != "lab" {
                    assert_eq!(x.phone, y.phone, "{rel} → {ext}");
                }
            }
        }
    }
}

fn parse_err(text: &[u8], name: &str) -> String {
    parse_alignment(text, Path::new(name), None)
        .expect_err(name)
        .to_string()
}

#[test]
fn bad_input_names_file_and_line() {
    let m = parse_err(b"0.0 0.1 a\n0.2 0.1 b\n", "rev.lab");
    assert!(m.starts_with("rev.lab:2:") && m.contains("reversed"), "{m}");
    let m = parse_err(b"0.0 0.1 a\n-0.5 0.1 b\n", "neg.lab");
    assert!(m.starts_with("neg.lab:2:"), "{m}");
    let m = parse_err(b"0.0 0.1 a\n0.1 zz b\n", "nan.lab");
    assert!(m.starts_with("nan.lab:2:"), "{m}");
    let m = parse_err(b"", "empty.lab");
    assert!(m.contains("empty"), "{m}");
    let m = parse_err(b"\x00\x01\x02\x03binary\xff\xfe", "bin.lab");
    assert!(m.starts_with("bin.lab:"), "{m}");
    let m = parse_err(b"File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n0\n1\n<exists>\n1\n\"IntervalTier\"\n\"phones\"\n0\n1\n2\n0\n0.5\n\"a\"\n", "trunc.TextGrid");
    assert!(
        m.starts_with("trunc.TextGrid:14:") && m.contains("truncated"),
        "{m}"
    );
    let m = parse_err(b"File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n0\n1\n<exists>\n1\n\"IntervalTier\"\n\"phones\"\n0\n1\n0\n", "emptytier.TextGrid");
    assert!(
        m.contains("emptytier.TextGrid:7:") && m.contains("empty"),
        "{m}"
    );
    let m = parse_err(
        b"STAT: hello\n=== begin forced alignment ===\n[ 0 10] -1.0 silB\n",
        "cut.log",
    );
    assert!(m.starts_with("cut.log:2:"), "{m}");
    let m = parse_err(b"STAT: Julius\n<search failed>\n", "failed.log");
    assert!(m.contains("no `=== begin forced alignment"), "{m}");
    let m = parse_err(b"0.00\tX\n0.10\tQ\n", "bad.tsv");
    assert!(m.starts_with("bad.tsv:2:"), "{m}");
    let m = parse_err(
        b"{\"mouthCues\": [ {\"start\": 0, \"end\": 1} ]}",
        "cue.json",
    );
    assert!(m.starts_with("cue.json:1:"), "{m}");
    let m = parse_err(b"#!MLF!#\n\"*/a.lab\"\n0 100000 a\n", "t.mlf");
    assert!(m.starts_with("t.mlf:2:") && m.contains("truncated"), "{m}");
}

#[test]
fn mlf_entries_and_gaps() {
    let text =
        b"#!MLF!#\n\"*/a.lab\"\n0 1000000 sil\n1000000 2000000 a\n.\n\"*/b.lab\"\n0 5000000 b\n.\n";
    let a = parse_alignment(text, Path::new("x.mlf"), None).expect("first");
    assert_eq!(a.format, Format::HtkMlf);
    assert_eq!(phones(&a), ["sil", "a"]);
    assert!(!a.warnings.is_empty());
    let b = parse_alignment(text, Path::new("x.mlf"), Some("b.lab")).expect("b");
    assert_eq!(phones(&b), ["b"]);
    assert_eq!(b.segments[0].line, 7);
    // Julius-style small overlap snapped, big gap kept.
    let al = parse_alignment(
        b"0 0.6415 a\n0.6410 1.0 silE\n1.5 2 a\n",
        Path::new("g.lab"),
        None,
    )
    .expect("snap");
    assert_eq!(al.segments[0].end, 0.6410);
    assert_eq!(al.segments[2].start, 1.5);
}
