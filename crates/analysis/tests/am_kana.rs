//! Transcript → phones against the segmentation kit's own output (corpus and real-voice labels),
//! romaji, errors, and a property test over arbitrary strings.

use kuchipaku_analysis::Error;
use kuchipaku_analysis::am::kana::{Boundary, PHONES, Transcript, is_model_phone, parse};
use proptest::prelude::*;

const SENTENCES: &str = include_str!("data/kana/sentences.tsv");
const PDAA: &str = include_str!("data/kana/pdaa_powerlaw.tsv");

fn parse_ok(text: &str) -> Transcript {
    match parse(text, "test") {
        Ok(t) => t,
        Err(e) => panic!("{text:?}: {e}"),
    }
}

fn phones(text: &str) -> String {
    parse_ok(text).phones_with_pauses().join(" ")
}

fn strip_sil(lab: &str) -> String {
    lab.split_whitespace()
        .filter(|p| *p != "silB" && *p != "silE")
        .collect::<Vec<_>>()
        .join(" ")
}

/// Every row of the corpus: the kit's input transcript gives exactly the kit's phones (minus
/// silB / silE, with `sp` where the transcript has ` sp `).
#[test]
fn corpus_transcripts_match_the_kit() {
    let mut n = 0;
    let mut pauses = 0;
    for line in SENTENCES.lines().skip(1) {
        let cols: Vec<&str> = line.split('\t').collect();
        assert_eq!(cols.len(), 8, "{line}");
        let (id, hira, kit) = (cols[0], cols[4], cols[6]);
        let t = parse_ok(hira);
        assert_eq!(
            t.phones_with_pauses().join(" "),
            strip_sil(kit),
            "{id}: {hira}"
        );
        assert!(t.warnings.is_empty(), "{id}: {:?}", t.warnings);
        pauses += t.words.iter().filter(|w| w.pause_before()).count();
        n += 1;
    }
    assert_eq!(n, 104);
    // 16 texts × 4 speakers; s01-s13 have 1-2 ` sp `, s17 has 4, s22 has 2.
    assert!(pauses > 64, "{pauses}");
}

/// The real-voice labels (Julius + the kit's model on a real speaker): same phones.
#[test]
fn pdaa_transcripts_match_the_labels() {
    let mut n = 0;
    for line in PDAA.lines().skip(1) {
        let cols: Vec<&str> = line.split('\t').collect();
        assert_eq!(cols.len(), 3, "{line}");
        let lab: Vec<&str> = cols[2]
            .split_whitespace()
            .filter(|p| !matches!(*p, "silB" | "silE" | "sp"))
            .collect();
        assert_eq!(parse_ok(cols[1]).phones(), lab, "{}: {}", cols[0], cols[1]);
        n += 1;
    }
    assert_eq!(n, 42);
}

/// The kit's own sample (`sample.txt` → `sample.julius.lab`).
#[test]
fn segkit_sample() {
    assert_eq!(
        phones("きょーわいいてんきだ"),
        "ky o: w a i i t e N k i d a"
    );
}

/// Open JTalk's phones in the kit's names (`cl` → `q`, devoiced `A I U E O` → `a i u e o`),
/// pauses dropped, runs of one vowel merged.
fn ojt_merged(ojt: &str) -> Vec<String> {
    let ph = ojt
        .split_whitespace()
        .filter(|p| !matches!(*p, "sil" | "pau"))
        .map(|p| match p {
            "cl" => "q".to_string(),
            "A" | "I" | "U" | "E" | "O" => p.to_lowercase(),
            _ => p.to_string(),
        })
        .collect();
    merge_vowels(ph)
}

fn merge_vowels(ph: Vec<String>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for p in ph {
        let short = p.trim_end_matches(':').to_string();
        let is_vowel = matches!(short.as_str(), "a" | "i" | "u" | "e" | "o");
        if is_vowel && out.last().is_some_and(|l| *l == short) {
            continue;
        }
        out.push(if is_vowel { short } else { p });
    }
    out
}

/// The corpus' Hepburn words (ー dropped) give the same phones as Open JTalk, up to vowel length.
#[test]
fn corpus_romaji_matches_open_jtalk() {
    let mut n = 0;
    for line in SENTENCES.lines().skip(1) {
        let cols: Vec<&str> = line.split('\t').collect();
        let (id, ojt, romaji) = (cols[0], cols[5], cols[7]);
        // The calibration rows have no romaji words of their own.
        if romaji.is_empty() {
            continue;
        }
        let got: Vec<String> = parse_ok(romaji)
            .phones()
            .into_iter()
            .map(str::to_string)
            .collect();
        let want = ojt_merged(ojt);
        assert_eq!(merge_vowels(got), want, "{id}: {romaji}");
        n += 1;
    }
    assert!(n >= 64, "{n}");
}

#[test]
fn romaji_equals_kana() {
    let cases = [
        ("mama ga pan o taberu", "ままが ぱんお たべる"),
        ("MAMA GA PAN O TABERU", "ままがぱんおたべる"),
        ("shi si", "し し"),
        ("chi ti", "ち ち"),
        ("tsu tu", "つ つ"),
        ("fu hu", "ふ ふ"),
        ("ji zi", "じ じ"),
        ("kya kyu kyo", "きゃ きゅ きょ"),
        ("sha sya shu syu sho syo", "しゃ しゃ しゅ しゅ しょ しょ"),
        ("cha tya chu tyu cho tyo", "ちゃ ちゃ ちゅ ちゅ ちょ ちょ"),
        (
            "ja zya jya ju zyu jo zyo",
            "じゃ じゃ じゃ じゅ じゅ じょ じょ",
        ),
        (
            "nya hya mya rya gya bya pya",
            "にゃ ひゃ みゃ りゃ ぎゃ びゃ ぴゃ",
        ),
        (
            "gakkou kissa matte ippai",
            "がっこう きっさ まって いっぱい",
        ),
        ("matcha kotchi", "まっちゃ こっち"),
        ("hon'ya honya", "ほんや ほにゃ"),
        ("konnichiwa", "こんにちわ"),
        ("minna onna", "みんな おんな"),
        ("shinbun shimbun", "しんぶん しんぶん"),
        ("sampo tempura", "さんぽ てんぷら"),
        ("kan kann", "かん かん"),
        ("tōkyō Tōkyō toukyou", "とーきょー とーきょー とうきょう"),
        ("okāsan okaasan", "おかーさん おかあさん"),
        ("ōkii oo", "おーきい おお"),
        ("ra-men", "らめん"),
        ("wo", "を"),
        ("wa wi we", "わ うぃ うぇ"),
        ("vaiorin", "ゔぁいおりん"),
        ("fa fi fe fo", "ふぁ ふぃ ふぇ ふぉ"),
        ("di du dyu", "でぃ どぅ でゅ"),
        ("tsa", "つぁ"),
        ("she che je", "しぇ ちぇ じぇ"),
        ("kekkon", "けっこん"),
        ("mamaがpan", "ままがぱん"),
        ("ｍａｍａ", "まま"),
        ("tôkyô", "とーきょー"),
        ("to\u{304}kyo\u{304}", "とーきょー"),
        ("sugoi~", "すごいー"),
        ("mot te", "もっ て"),
        ("mat chi", "まっ ち"),
    ];
    for (romaji, kana) in cases {
        assert_eq!(phones(romaji), phones(kana), "{romaji} vs {kana}");
    }
    assert_eq!(
        phones("mama ga pan o taberu"),
        "m a m a g a p a N o t a b e r u"
    );
    assert_eq!(phones("tōkyō"), "t o: ky o:");
    assert_eq!(phones("gakkou"), "g a q k o u");
    assert_eq!(phones("shinbun"), "sh i N b u N");
    assert_eq!(phones("konnichiwa"), "k o N n i ch i w a");
}

#[test]
fn kana_table() {
    let cases = [
        ("は へ を", "h a h e o"),
        ("ゐ ゑ ヰ ヱ", "i e i e"),
        ("ぢ づ", "j i z u"),
        ("ふ つ ち し じ", "f u ts u ch i sh i j i"),
        ("きゃ しゃ ちゃ じゃ", "ky a sh a ch a j a"),
        (
            "にゃ ひゃ みゃ りゃ ぎゃ びゃ ぴゃ",
            "ny a hy a my a ry a gy a by a py a",
        ),
        ("ぢゃ ぢゅ ぢょ", "j a j u j o"),
        ("てぃ でぃ とぅ どぅ", "t i d i t u d u"),
        ("ふぁ うぃ うぇ うぉ", "f a w i w e w o"),
        ("しぇ ちぇ じぇ", "sh e ch e j e"),
        ("つぁ つぃ つぇ つぉ", "ts a ts i ts e ts o"),
        ("ゔぁ ゔぃ ゔ ゔぇ ゔぉ", "b a b i b u b e b o"),
        ("ヴァ ヴィ ヴ ヴェ ヴォ", "b a b i b u b e b o"),
        ("ぁぃぅぇぉ", "a i u e o"),
        ("ゃゅょゎ", "y a y u y o w a"),
        ("ヵ ヶ", "k a k e"),
        ("くぁ ぐぁ くゎ", "k w a g w a k w a"),
        ("いぇ", "y e"),
        ("でゅ ふゅ てゅ", "dy u hy u ch u"),
        ("きぇ にぇ", "ky e ny e"),
        ("すぃ ずぃ", "s i z i"),
        ("かぁ ねぇ", "k a a n e e"),
        ("っ ん", "q N"),
        ("あっ", "a q"),
        ("ゝ いすゞ", "i s u z u"),
        ("あーーー", "a:"),
        ("かあ", "k a a"),
        ("おお", "o o"),
        ("いい", "i i"),
        ("ゟ ヿ", "y o r i k o t o"),
        ("か\u{309A}", "g a"),
        ("こゝろ みすゞ", "k o k o r o m i s u z u"),
    ];
    for (kana, want) in cases {
        let t = parse_ok(kana);
        assert_eq!(t.phones().join(" "), want, "{kana}");
    }
}

#[test]
fn every_kana_reads() {
    for c in ('\u{3041}'..='\u{3096}').chain('\u{30A1}'..='\u{30FA}') {
        let t = parse_ok(&c.to_string());
        assert!(!t.phones().is_empty(), "{c}");
        assert!(t.phones().iter().all(|p| is_model_phone(p)), "{c}");
    }
    for c in "ｦｧｨｩｪｫｬｭｮｯｱｲｳｴｵｶｷｸｹｺｻｼｽｾｿﾀﾁﾂﾃﾄﾅﾆﾇﾈﾉﾊﾋﾌﾍﾎﾏﾐﾑﾒﾓﾔﾕﾖﾗﾘﾙﾚﾛﾜﾝ".chars()
    {
        assert!(!parse_ok(&c.to_string()).phones().is_empty(), "{c}");
    }
}

#[test]
fn half_width_katakana() {
    assert_eq!(phones("ｺﾝﾆﾁﾊ"), phones("こんにちは"));
    assert_eq!(phones("ｶﾞﾊﾟｳﾞ"), phones("がぱゔ"));
    assert_eq!(phones("ﾗｰﾒﾝ｡ｽｰﾌﾟ"), phones("らーめん。すーぷ"));
    assert_eq!(phones("ﾗｰﾒﾝ｡ｽｰﾌﾟ"), "r a: m e N sp s u: p u");
    // A separate voicing mark: ワ゛ is ヷ; the word's text keeps the mark.
    assert_eq!(phones("ワ゛イン"), "b a i N");
    let t = parse_ok("ｶﾞ か\u{3099}");
    assert_eq!(t.phones().join(" "), "g a g a");
    assert_eq!(t.words[0].text, "ｶﾞ");
    assert_eq!(t.words[1].text, "か\u{3099}");
    // A mark with nothing to modify is ignored, with a warning naming it.
    let t = parse_ok("あ゛");
    assert_eq!(t.phones().join(" "), "a");
    assert!(
        t.warnings[0].contains("character 2 `゛`"),
        "{:?}",
        t.warnings
    );
}

#[test]
fn long_vowel_mark() {
    assert_eq!(phones("らーめん"), "r a: m e N");
    assert_eq!(phones("すーぷ"), "s u: p u");
    for (text, want, pos) in [
        ("ー", None, 1),
        ("ーあ", Some("a"), 1),
        ("かんー", Some("k a N"), 3),
        ("かっー", Some("k a q"), 3),
        ("か ーあ", Some("k a a"), 3),
    ] {
        match (parse(text, "t"), want) {
            (Ok(t), Some(w)) => {
                assert_eq!(t.phones().join(" "), w, "{text}");
                assert_eq!(t.warnings.len(), 1, "{text}: {:?}", t.warnings);
                assert!(
                    t.warnings[0].contains(&format!("character {pos} `ー`")),
                    "{:?}",
                    t.warnings
                );
            }
            (Err(Error::Transcript { position: 0, .. }), None) => {}
            (r, _) => panic!("{text}: {r:?}"),
        }
    }
}

#[test]
fn word_structure() {
    let t = parse_ok("「ままが」　ぱんお、たべる sp のを! ");
    let texts: Vec<&str> = t.words.iter().map(|w| w.text.as_str()).collect();
    assert_eq!(texts, ["ままが", "ぱんお", "たべる", "のを"]);
    let starts: Vec<usize> = t.words.iter().map(|w| w.start_char).collect();
    assert_eq!(starts, [2, 7, 11, 18]);
    let b: Vec<Boundary> = t.words.iter().map(|w| w.boundary_before).collect();
    assert_eq!(
        b,
        [
            Boundary::Optional,
            Boundary::Optional,
            Boundary::Pause,
            Boundary::Pause
        ]
    );
    assert_eq!(
        t.phones_with_pauses().join(" "),
        "m a m a g a p a N o sp t a b e r u sp n o o"
    );
    // Leading and trailing pauses are dropped; several marks make one pause.
    let t = parse_ok("。、 sp あい sp 、。うえ。 sp ");
    assert_eq!(t.phones_with_pauses().join(" "), "a i sp u e");
    assert_eq!(t.words.len(), 2);
    // Brackets and ・ separate words without a pause.
    let t = parse_ok("あ・い(う)「え」『お』");
    assert_eq!(t.words.len(), 5);
    assert!(t.words.iter().all(|w| !w.pause_before()));
    // Every pause mark.
    for m in ["、", "。", "，", "．", ",", ".", "!", "?", "！", "？", "…"] {
        let t = parse_ok(&format!("あ{m}い"));
        assert_eq!(t.phones_with_pauses().join(" "), "a sp i", "{m}");
    }
    // Romaji words with positions.
    let t = parse_ok("mama  ga pan");
    let starts: Vec<usize> = t.words.iter().map(|w| w.start_char).collect();
    assert_eq!(starts, [1, 7, 10]);
    assert_eq!(t.words[2].text, "pan");
}

fn err(text: &str) -> (usize, String, String) {
    match parse(text, "t.txt") {
        Err(Error::Transcript {
            source_name,
            position,
            character,
            message,
        }) => {
            assert_eq!(source_name, "t.txt");
            (position, character, message)
        }
        other => panic!("{text:?}: expected a transcript error, got {other:?}"),
    }
}

#[test]
fn errors_name_the_position() {
    let (pos, c, msg) = err("ママが猫");
    assert_eq!((pos, c.as_str()), (4, "猫"));
    assert!(msg.contains("kanji need a reading"), "{msg}");
    let (pos, c, msg) = err("あい 3こ");
    assert_eq!((pos, c.as_str()), (4, "3"));
    assert!(msg.contains("write numbers in kana"), "{msg}");
    let (pos, c, _) = err("あい ３こ");
    assert_eq!((pos, c.as_str()), (4, "３"));
    let (pos, c, msg) = err("mama xq");
    assert_eq!((pos, c.as_str()), (6, "x"));
    assert!(msg.contains("romaji"), "{msg}");
    let (pos, c, _) = err("pall");
    assert_eq!((pos, c.as_str()), (3, "l"));
    let (pos, c, msg) = err("pak");
    assert_eq!((pos, c.as_str()), (3, "k"));
    assert!(msg.contains("needs a vowel"), "{msg}");
    let (pos, c, _) = err("ﾏﾏ😀");
    assert_eq!((pos, c.as_str()), (3, "😀"));
    let (pos, c, _) = err("ａｂｃ");
    assert_eq!((pos, c.as_str()), (2, "ｂ"));
    let (pos, c, msg) = err("привет");
    assert_eq!((pos, c.as_str()), (1, "п"));
    assert!(msg.contains("script"), "{msg}");
    let (pos, c, _) = err("ｶﾞｯ々");
    // ｶﾞ is two input characters.
    assert_eq!((pos, c.as_str()), (4, "々"));
    for empty in ["", "   ", "\u{3000}\n\t"] {
        let (pos, _, msg) = err(empty);
        assert_eq!(pos, 0);
        assert_eq!(msg, "the transcript is empty");
    }
    let (pos, _, msg) = err("、。 sp ー");
    assert_eq!(pos, 0);
    assert!(msg.starts_with("the transcript is empty"), "{msg}");
    // The message is one line naming the source and the character.
    let e = parse("ママが猫", "line.txt").unwrap_err().to_string();
    assert!(e.starts_with("line.txt: character 4 `猫`: kanji"), "{e}");
}

#[test]
fn phone_set() {
    assert_eq!(PHONES.len(), 43);
    let mut sorted = PHONES.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), 43);
}

fn check_invariants(s: &str) {
    if let Ok(t) = parse(s, "p") {
        let n = s.chars().count();
        assert!(!t.words.is_empty());
        assert_eq!(t.words[0].boundary_before, Boundary::Optional);
        let mut last = 0;
        for w in &t.words {
            assert!(!w.phones.is_empty(), "{s:?}");
            assert!(
                w.phones
                    .iter()
                    .all(|p| is_model_phone(p) && !matches!(p.as_str(), "sp" | "silB" | "silE")),
                "{s:?}: {:?}",
                w.phones
            );
            assert!(w.start_char > last && w.start_char <= n, "{s:?}");
            assert!(!w.text.is_empty());
            last = w.start_char;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn never_panics_any_string(s in "\\PC{0,40}") {
        check_invariants(&s);
    }

    #[test]
    fn never_panics_kana_like(s in "[ぁ-ゖァ-ヺーｦ-ﾟ゙゚゛゜ゝゞヽヾ、。 a-zA-Zāōū'\\-]{0,30}") {
        check_invariants(&s);
    }

    #[test]
    fn romaji_words_are_valid(s in "([kgsztdnhbpmyrwfjv]?[aiueo]|n'|sh[aiuo]|ch[aiuo]|ts[u]|ky[auo]|kk[a]|tt[e]| ){1,20}") {
        let t = parse(&s, "p");
        if s.trim().is_empty() {
            prop_assert!(t.is_err());
        } else {
            prop_assert!(t.is_ok(), "{:?}: {:?}", s, t);
        }
        check_invariants(&s);
    }
}
