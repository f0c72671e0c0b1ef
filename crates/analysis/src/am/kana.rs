//! Transcript → the model's phones: hiragana, katakana (full- and half-width) and romaji
//! (Hepburn or Kunrei), split into words at spaces and punctuation.
//!
//! *Over 800 lines on purpose: one parser for three scripts whose rules interact (long vowels,
//! small kana, っ, ん, romaji spellings), with the kana chart as code (its last 330 lines) beside the
//! parser that uses it.*
//!
//! The phone set is the segmentation kit's 43 monophones ([`PHONES`]). The conversion table is
//! our own, written from the phone set and the kana chart; where the kit has a convention we
//! follow it, checked against the kit's own output (`shared/corpus` and `shared/realvoice`):
//!
//! * kana are read **as written**: は and へ are `h a` / `h e` even as particles, を is `o`
//!   (write the particles わ / え if you want `w a` / `e`);
//! * a doubled vowel stays two phones (おおきい → `o o k i i`, いい → `i i`, かあ → `k a a`:
//!   what the kit's real-voice labels show); only `ー` (also `〜`, `~`, half-width `ｰ`) makes a
//!   long vowel (`a` → `a:`), and a run `ーーー` is one long vowel;
//! * `ー` with no vowel before it in the same word (at the start of a word, after ん or っ)
//!   is ignored, with a warning in [`Transcript::warnings`];
//! * っ is `q` (also word-final: あっ → `a q`), ん is `N`, ゐ / ゑ are `i` / `e`, ぢ / づ are
//!   `j i` / `z u`, ヴ is `b u` (the set has no `v`);
//! * foreign-sound kana take the nearest phone of the set: ティ `t i`, ディ `d i`, トゥ `t u`,
//!   ドゥ `d u`, ファ フィ フェ フォ `f a …`, ウィ `w i`, ウェ `w e`, ウォ `w o`, シェ `sh e`,
//!   チェ `ch e`, ジェ `j e`, ツァ `ts a`, ヴァ `b a`, イェ `y e`, デュ `dy u`, フュ `hy u`,
//!   テュ `ch u` (there is no `ty`; one phone, not `t y`, keeps the minimum duration short),
//!   クァ / クヮ `k w a`, グァ `g w a`, スィ `s i`, ズィ `z i`, キェ ニェ … `ky e`, `ny e` …; a
//!   small kana with no such combination is read on its own (かぁ → `k a a`, a lone ゃ →
//!   `y a`);
//! * ヵ is `k a`, ヶ is `k e` (its kana value: as a counter it is read か or が, write that);
//!   ゝ / ゞ repeat the kana before them (unvoiced / voiced); ヿ is こと, ゟ is より;
//!   か゚ (the nasal g of dictionaries) is `g`.
//!
//! Romaji: Hepburn and Kunrei (`shi`/`si`, `chi`/`ti`, `tsu`/`tu`, `fu`/`hu`, `ji`/`zi`,
//! `sha`/`sya`, `cha`/`tya`, `ja`/`zya`/`jya`), case-insensitive; a doubled consonant (`kk`,
//! `ss`, `tt`, `pp`, `tch`) is `q`, also split over two words as word-by-word romanisations
//! write it (`mot te` = もって); `n` before a consonant, at the end, or as `n'` / `nn` (before a
//! consonant or at the end) is `N`, so `konnichiwa` is `k o N n i …`; `m` before `b`, `m`, `p`
//! is `N`; `ā ī ū ē ō` (and `â …`, or a combining macron) are long vowels, `aa` and `ou` stay
//! two vowels (as in kana); `wo` is `o` (を); `di`, `du`, `dyu` are the loan-word ディ, ドゥ, デュ
//! (not Nihon-shiki ぢ, づ); `v` is `b`; `kwa`, `gwa` are `k w a`, `g w a`; hyphens and
//! apostrophes are ignored. `l`, `q`, `x`, a lone `c` and a consonant without a vowel are
//! errors. Kana and romaji may be mixed, even within a word.
//!
//! Words: spaces (ASCII or ideographic) separate words, between which the aligner may insert an
//! optional `sp`; an `sp` token (the kit's transcripts) or punctuation
//! (`、。，．,.!?！？…‥：；` and dashes) marks a pause; brackets, quotes, `・` and `/` only
//! separate words. A pause at the very start or end is dropped (silB / silE cover it), and
//! several marks in a row make one pause. Half-width katakana, full-width Latin letters and
//! separate or combining voicing marks are normalised first; error positions always count
//! characters of the original text (1-based).
//!
//! Anything else is an [`Error::Transcript`] at its position: kanji ("kanji need a reading"),
//! digits ("write numbers in kana"), Latin letters that cannot be romaji, other scripts, emoji
//! and symbols. An empty transcript is an error at position 0.

use crate::error::{Error, Result};

/// The model's 43 phones (the segmentation kit's monophone set).
pub const PHONES: [&str; 43] = [
    "N", "a", "a:", "b", "by", "ch", "d", "dy", "e", "e:", "f", "g", "gy", "h", "hy", "i", "i:",
    "j", "k", "ky", "m", "my", "n", "ny", "o", "o:", "p", "py", "q", "r", "ry", "s", "sh", "silB",
    "silE", "sp", "t", "ts", "u", "u:", "w", "y", "z",
];

/// Whether `p` is one of the model's phones.
pub fn is_model_phone(p: &str) -> bool {
    PHONES.contains(&p)
}

/// What separates a word from the one before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Boundary {
    /// A space (or nothing more than a bracket / `・`): the aligner may insert an optional `sp`.
    #[default]
    Optional,
    /// Punctuation or an explicit ` sp `: the speaker is expected to pause here.
    Pause,
}

/// One word of a transcript and its phones (never empty; never `sp`, `silB`, `silE`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Word {
    pub phones: Vec<String>,
    /// The word as written in the input (before normalisation).
    pub text: String,
    /// 1-based character index of the word's first character in the input.
    pub start_char: usize,
    /// The boundary before this word; always [`Boundary::Optional`] for the first word (a pause
    /// before the first word is silB's).
    pub boundary_before: Boundary,
}

impl Word {
    /// Whether the transcript marks a pause before this word.
    pub fn pause_before(&self) -> bool {
        self.boundary_before == Boundary::Pause
    }
}

/// A transcript as words of phones, in order.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Transcript {
    pub words: Vec<Word>,
    /// Things that were tolerated and ignored (a `ー` with no vowel, a stray voicing mark), one
    /// line each, naming the source and the character position.
    pub warnings: Vec<String>,
}

impl Transcript {
    /// All phones in order, without pauses.
    pub fn phones(&self) -> Vec<&str> {
        self.words
            .iter()
            .flat_map(|w| w.phones.iter().map(String::as_str))
            .collect()
    }

    /// All phones in order with `sp` at every [`Boundary::Pause`] (what the segmentation kit
    /// reads when the transcript has ` sp ` there).
    pub fn phones_with_pauses(&self) -> Vec<&str> {
        let mut out = Vec::new();
        for w in &self.words {
            if w.pause_before() {
                out.push("sp");
            }
            out.extend(w.phones.iter().map(String::as_str));
        }
        out
    }
}

const KANJI_MESSAGE: &str = "kanji need a reading: write the transcript in kana (a dictionary-based reading is not supported yet)";

/// Reads a transcript. `source_name` names it in errors and warnings (a file name, `--text`).
pub fn parse(text: &str, source_name: &str) -> Result<Transcript> {
    let original: Vec<char> = text.chars().collect();
    let norm = normalise(&original, source_name)?;
    let mut p = Parser {
        source_name,
        original: &original,
        words: Vec::new(),
        warnings: norm.warnings,
        cur: None,
        pending_pause: false,
    };
    p.run(&norm.chars)?;
    if p.words.is_empty() {
        return Err(Error::Transcript {
            source_name: source_name.to_string(),
            position: 0,
            character: String::new(),
            message: "the transcript is empty (it has no kana or romaji)".to_string(),
        });
    }
    Ok(Transcript {
        words: p.words,
        warnings: p.warnings,
    })
}

// ---------------------------------------------------------------------------------------------
// Normalisation

/// A character after normalisation, with the 1-based position of the input character it came
/// from.
#[derive(Debug, Clone, Copy)]
struct Nc {
    c: char,
    pos: usize,
}

struct Normalised {
    chars: Vec<Nc>,
    warnings: Vec<String>,
}

const HALF_KATAKANA: &str = "ｦｧｨｩｪｫｬｭｮｯｰｱｲｳｴｵｶｷｸｹｺｻｼｽｾｿﾀﾁﾂﾃﾄﾅﾆﾇﾈﾉﾊﾋﾌﾍﾎﾏﾐﾑﾒﾓﾔﾕﾖﾗﾘﾙﾚﾛﾜﾝ";
const FULL_KATAKANA: &str = "ヲァィゥェォャュョッーアイウエオカキクケコサシスセソタチツテトナニヌネノハヒフヘホマミムメモヤユヨラリルレロワン";
const UNVOICED: &str = "かきくけこさしすせそたちつてとはひふへほう";
const VOICED: &str = "がぎぐげござじずぜぞだぢづでどばびぶべぼゔ";
const H_ROW: &str = "はひふへほ";
const P_ROW: &str = "ぱぴぷぺぽ";

fn lookup(from: &str, to: &str, c: char) -> Option<char> {
    from.chars()
        .position(|x| x == c)
        .and_then(|i| to.chars().nth(i))
}

/// ゛: か → が, う → ゔ.
fn voiced(c: char) -> Option<char> {
    lookup(UNVOICED, VOICED, c)
}

/// ゜: は → ぱ; on the か row (か゚, the nasal g of linguistics texts) the nearest phone is `g`.
fn semi_voiced(c: char) -> Option<char> {
    lookup(H_ROW, P_ROW, c).or_else(|| {
        if "かきくけこ".contains(c) {
            voiced(c)
        } else {
            None
        }
    })
}

/// が → か, ぱ → は (for the iteration mark ゝ).
fn unvoiced(c: char) -> char {
    lookup(VOICED, UNVOICED, c)
        .or_else(|| lookup(P_ROW, H_ROW, c))
        .unwrap_or(c)
}

fn is_small(c: char) -> bool {
    "ぁぃぅぇぉゃゅょゎ".contains(c)
}

/// Katakana → hiragana, one character (ヷヸヹヺ, ヿ and ゟ become two).
fn to_hiragana(c: char, out: &mut Vec<char>) {
    match c {
        '\u{30A1}'..='\u{30F6}' | '\u{30FD}' | '\u{30FE}' => {
            out.push(char::from_u32(c as u32 - 0x60).unwrap_or(c));
        }
        'ヷ' => out.extend(['ゔ', 'ぁ']),
        'ヸ' => out.extend(['ゔ', 'ぃ']),
        'ヹ' => out.extend(['ゔ', 'ぇ']),
        'ヺ' => out.extend(['ゔ', 'ぉ']),
        'ヿ' => out.extend(['こ', 'と']),
        'ゟ' => out.extend(['よ', 'り']),
        _ => out.push(c),
    }
}

fn macron_vowel(c: char) -> Option<char> {
    Some(match c {
        'ā' | 'Ā' | 'â' | 'Â' => 'a',
        'ī' | 'Ī' | 'î' | 'Î' => 'i',
        'ū' | 'Ū' | 'û' | 'Û' => 'u',
        'ē' | 'Ē' | 'ê' | 'Ê' => 'e',
        'ō' | 'Ō' | 'ô' | 'Ô' => 'o',
        _ => return None,
    })
}

fn with_macron(v: char) -> char {
    match v {
        'a' => 'ā',
        'i' => 'ī',
        'u' => 'ū',
        'e' => 'ē',
        _ => 'ō',
    }
}

/// Half-width katakana, full-width ASCII, katakana → hiragana, voicing marks joined to their
/// kana, iteration marks resolved, Latin lower-cased (long vowels as `āīūēō`).
fn normalise(original: &[char], source_name: &str) -> Result<Normalised> {
    let mut chars: Vec<Nc> = Vec::with_capacity(original.len());
    let mut warnings = Vec::new();
    let mut last_kana: Option<char> = None;
    let mut buf = Vec::with_capacity(2);
    for (i, &c0) in original.iter().enumerate() {
        let pos = i + 1;
        // Half-width katakana and full-width ASCII.
        let c = if let Some(k) = lookup(HALF_KATAKANA, FULL_KATAKANA, c0) {
            k
        } else {
            match c0 {
                '\u{FF01}'..='\u{FF5E}' => char::from_u32(c0 as u32 - 0xFEE0).unwrap_or(c0),
                '｡' => '。',
                '｢' => '「',
                '｣' => '」',
                '､' => '、',
                '･' => '・',
                'ﾞ' => '\u{3099}',
                'ﾟ' => '\u{309A}',
                '゛' => '\u{3099}',
                '゜' => '\u{309A}',
                _ => c0,
            }
        };
        // Marks that modify the character before them.
        if matches!(c, '\u{3099}' | '\u{309A}' | '\u{0304}' | '\u{0302}') {
            // ワ゛ ヰ゛ ヱ゛ ヲ゛ (ヷ ヸ ヹ ヺ written with a separate mark).
            if c == '\u{3099}'
                && let Some(p) = chars.last_mut().filter(|p| p.pos + 1 == pos)
                && let Some(v) = lookup("わゐゑを", "ぁぃぇぉ", p.c)
            {
                p.c = 'ゔ';
                let at = p.pos;
                chars.push(Nc { c: v, pos: at });
                last_kana = Some('ゔ');
                continue;
            }
            let prev = chars
                .last_mut()
                .filter(|p| p.pos + 1 == pos || p.pos == pos);
            let joined = prev.and_then(|p| {
                let new = match c {
                    '\u{3099}' => voiced(p.c),
                    '\u{309A}' => semi_voiced(p.c),
                    _ => "aiueo".contains(p.c).then(|| with_macron(p.c)),
                }?;
                p.c = new;
                Some(new)
            });
            match joined {
                Some(k) if c == '\u{3099}' || c == '\u{309A}' => last_kana = Some(k),
                Some(_) => {}
                None => warnings.push(format!(
                    "{source_name}: character {pos} `{c0}`: a voicing or length mark with nothing it can modify before it: ignored"
                )),
            }
            continue;
        }
        if c.is_ascii_uppercase() {
            chars.push(Nc {
                c: c.to_ascii_lowercase(),
                pos,
            });
            continue;
        }
        if let Some(v) = macron_vowel(c) {
            chars.push(Nc {
                c: with_macron(v),
                pos,
            });
            continue;
        }
        buf.clear();
        to_hiragana(c, &mut buf);
        for &h in &buf {
            let h = match h {
                'ゝ' | 'ゞ' => {
                    let Some(prev) = last_kana else {
                        warnings.push(format!(
                            "{source_name}: character {pos} `{c0}`: an iteration mark with no kana before it: ignored"
                        ));
                        continue;
                    };
                    let base = unvoiced(prev);
                    if h == 'ゞ' {
                        voiced(base).unwrap_or(base)
                    } else {
                        base
                    }
                }
                _ => h,
            };
            if ('\u{3041}'..='\u{3096}').contains(&h) && !is_small(h) {
                last_kana = Some(h);
            }
            chars.push(Nc { c: h, pos });
        }
    }
    if original.iter().all(|c| c.is_whitespace()) {
        return Err(Error::Transcript {
            source_name: source_name.to_string(),
            position: 0,
            character: String::new(),
            message: "the transcript is empty".to_string(),
        });
    }
    Ok(Normalised { chars, warnings })
}

// ---------------------------------------------------------------------------------------------
// Words

enum Class {
    Space,
    Pause,
    Separator,
    Ignored,
    Long,
    Kana,
    Latin,
}

fn classify(c: char) -> Option<Class> {
    Some(match c {
        c if c.is_whitespace() => Class::Space,
        'ー' | '〜' | '~' => Class::Long,
        '、' | '。' | ',' | '.' | '!' | '?' | '…' | '‥' | ':' | ';' | '—' | '―' => {
            Class::Pause
        }
        '・' | '「' | '」' | '『' | '』' | '(' | ')' | '[' | ']' | '{' | '}' | '【' | '】'
        | '〈' | '〉' | '《' | '》' | '〔' | '〕' | '"' | '“' | '”' | '/' | '|' | '*' | '_' => {
            Class::Separator
        }
        '-' | '‐' | '‑' | '゠' | '\'' | '’' | '‘' | '\u{FEFF}' | '\u{200B}' | '\u{200C}'
        | '\u{200D}' | '\u{2060}' => Class::Ignored,
        '\u{3041}'..='\u{3096}' => Class::Kana,
        'a'..='z' | 'ā' | 'ī' | 'ū' | 'ē' | 'ō' => Class::Latin,
        _ => return None,
    })
}

fn is_kanji(c: char) -> bool {
    matches!(c,
        '\u{2E80}'..='\u{2FDF}'
        | '\u{3005}' | '\u{3006}'
        | '\u{3400}'..='\u{4DBF}'
        | '\u{4E00}'..='\u{9FFF}'
        | '\u{F900}'..='\u{FAFF}'
        | '\u{20000}'..='\u{3FFFF}')
}

/// Why a character cannot be read.
fn unreadable_message(c: char) -> String {
    if is_kanji(c) {
        KANJI_MESSAGE.to_string()
    } else if c.is_numeric() {
        "write numbers in kana".to_string()
    } else if c.is_alphabetic() && ((c as u32) < 0x0250 || ('\u{1E00}'..='\u{1EFF}').contains(&c)) {
        "not romaji: write the word in kana, or in Hepburn / Kunrei romaji".to_string()
    } else if c.is_alphabetic() {
        "not kana or romaji: this script is not supported; write the transcript in kana".to_string()
    } else {
        "not kana, romaji, a space or punctuation: write it in kana, or remove it".to_string()
    }
}

struct WordBuilder {
    start: usize,
    end: usize,
    phones: Vec<&'static str>,
}

struct Parser<'a> {
    source_name: &'a str,
    original: &'a [char],
    words: Vec<Word>,
    warnings: Vec<String>,
    cur: Option<WordBuilder>,
    pending_pause: bool,
}

impl Parser<'_> {
    fn error(&self, pos: usize, message: impl Into<String>) -> Error {
        Error::Transcript {
            source_name: self.source_name.to_string(),
            position: pos,
            character: self
                .original
                .get(pos.wrapping_sub(1))
                .map(|c| c.to_string())
                .unwrap_or_default(),
            message: message.into(),
        }
    }

    fn warn(&mut self, pos: usize, message: &str) {
        let c = self
            .original
            .get(pos.wrapping_sub(1))
            .copied()
            .unwrap_or(' ');
        self.warnings.push(format!(
            "{}: character {pos} `{c}`: {message}",
            self.source_name
        ));
    }

    fn word(&mut self, pos: usize) -> &mut WordBuilder {
        let w = self.cur.get_or_insert(WordBuilder {
            start: pos,
            end: pos,
            phones: Vec::new(),
        });
        w.end = w.end.max(pos);
        w
    }

    fn finish_word(&mut self) {
        let Some(w) = self.cur.take() else {
            return;
        };
        if w.phones.is_empty() {
            return;
        }
        let boundary_before = if self.pending_pause && !self.words.is_empty() {
            Boundary::Pause
        } else {
            Boundary::Optional
        };
        self.pending_pause = false;
        // A voicing or length mark after the last character belongs to the word.
        let mut end = w.end;
        while self.original.get(end).is_some_and(|&c| {
            matches!(
                c,
                '\u{3099}' | '\u{309A}' | '\u{0304}' | '\u{0302}' | 'ﾞ' | 'ﾟ' | '゛' | '゜'
            )
        }) {
            end += 1;
        }
        let text = self
            .original
            .get(w.start - 1..end)
            .map(|s| s.iter().collect())
            .unwrap_or_default();
        self.words.push(Word {
            phones: w.phones.into_iter().map(str::to_string).collect(),
            text,
            start_char: w.start,
            boundary_before,
        });
    }

    fn run(&mut self, chars: &[Nc]) -> Result<()> {
        let mut i = 0;
        while i < chars.len() {
            let Nc { c, pos } = chars[i];
            let Some(class) = classify(c) else {
                let orig = self.original.get(pos - 1).copied().unwrap_or(c);
                return Err(self.error(pos, unreadable_message(orig)));
            };
            match class {
                Class::Space => self.finish_word(),
                Class::Pause => {
                    self.finish_word();
                    self.pending_pause = true;
                }
                Class::Separator => self.finish_word(),
                Class::Ignored => {
                    if self.cur.is_some() {
                        self.word(pos);
                    }
                }
                Class::Long => self.long_mark(pos),
                Class::Kana => {
                    let small = chars
                        .get(i + 1)
                        .map(|n| n.c)
                        .filter(|&s| is_small(s) && !is_small(c));
                    let w = self.word(pos);
                    let used_small = kana_mora(c, small, &mut w.phones);
                    if used_small {
                        i += 1;
                        let p = chars[i].pos;
                        self.word(p);
                    }
                }
                Class::Latin => {
                    let mut j = i;
                    while j < chars.len()
                        && (matches!(classify(chars[j].c), Some(Class::Latin))
                            || matches!(chars[j].c, '\'' | '’' | '-' | '‐' | '‑'))
                    {
                        j += 1;
                    }
                    // The first letter of the next word, when only spaces come between.
                    let after = chars[j..]
                        .iter()
                        .find(|n| !n.c.is_whitespace())
                        .map(|n| n.c)
                        .filter(|&c| {
                            j < chars.len() && chars[j].c.is_whitespace() && c.is_ascii_lowercase()
                        });
                    self.latin_run(&chars[i..j], after)?;
                    i = j;
                    continue;
                }
            }
            i += 1;
        }
        self.finish_word();
        Ok(())
    }

    fn long_mark(&mut self, pos: usize) {
        let last = self.cur.as_ref().and_then(|w| w.phones.last().copied());
        let long = match last {
            Some("a") => Some("a:"),
            Some("i") => Some("i:"),
            Some("u") => Some("u:"),
            Some("e") => Some("e:"),
            Some("o") => Some("o:"),
            Some("a:" | "i:" | "u:" | "e:" | "o:") => None,
            Some("N") => {
                self.warn(
                    pos,
                    "a long-vowel mark after ん has no vowel to lengthen: ignored",
                );
                None
            }
            Some("q") => {
                self.warn(
                    pos,
                    "a long-vowel mark after っ has no vowel to lengthen: ignored",
                );
                None
            }
            _ => {
                self.warn(
                    pos,
                    "a long-vowel mark at the start of a word has no vowel to lengthen: ignored",
                );
                None
            }
        };
        if self.cur.is_some() {
            let w = self.word(pos);
            if let Some(l) = long
                && let Some(p) = w.phones.last_mut()
            {
                *p = l;
            }
        }
    }

    /// A run of Latin letters (with apostrophes and hyphens): `sp`, or romaji.
    ///
    /// `after` is the first letter of the next word when only spaces come between: a consonant
    /// that ends a word before the same consonant is `q` (`mot te` = もって, as word-by-word
    /// romanisations write it).
    fn latin_run(&mut self, run: &[Nc], after: Option<char>) -> Result<()> {
        if run.len() == 2 && run[0].c == 's' && run[1].c == 'p' {
            self.finish_word();
            self.pending_pause = true;
            return Ok(());
        }
        let letters: Vec<Nc> = run
            .iter()
            .copied()
            .filter(|n| !matches!(n.c, '\'' | '’' | '-' | '‐' | '‑'))
            .collect();
        // Separators stay visible to `n` (n'a is ん + あ), so keep the raw run for lookups.
        let raw: Vec<char> = run.iter().map(|n| n.c).collect();
        let mut phones: Vec<&'static str> = Vec::new();
        let mut k = 0;
        // Index into `raw` of each letter.
        let raw_index: Vec<usize> = run
            .iter()
            .enumerate()
            .filter(|(_, n)| !matches!(n.c, '\'' | '’' | '-' | '‐' | '‑'))
            .map(|(i, _)| i)
            .collect();
        while k < letters.len() {
            let Nc { c, pos } = letters[k];
            let at = |d: usize| letters.get(k + d).map(|n| n.c);
            let raw_next = raw.get(raw_index[k] + 1).copied();
            if let Some(v) = vowel(c) {
                phones.push(v);
                k += 1;
                continue;
            }
            match c {
                'n' => {
                    let next = raw_next;
                    if next.is_some_and(is_vowel_letter) {
                        // na ni nu ne no: handled by the onset table below.
                    } else if next == Some('y') && at(2).is_some_and(is_vowel_letter) {
                        // nya …
                    } else if next == Some('n')
                        && !at(2).is_some_and(|x| is_vowel_letter(x) || x == 'y')
                    {
                        // IME-style `nn` for ん.
                        phones.push("N");
                        k += 2;
                        continue;
                    } else {
                        phones.push("N");
                        k += 1;
                        continue;
                    }
                }
                'm' if matches!(raw_next, Some('b' | 'm' | 'p')) => {
                    phones.push("N");
                    k += 1;
                    continue;
                }
                _ => {}
            }
            // Doubled consonant (kk, ss, tt, pp, …) or tch: っ.
            let doubles = "kgszjtdhfbprwvc".contains(c);
            if raw_next == Some(c) && doubles {
                phones.push("q");
                k += 1;
                continue;
            }
            if k + 1 == letters.len()
                && raw_next.is_none()
                && doubles
                && (after == Some(c) || (c == 't' && after == Some('c')))
            {
                phones.push("q");
                k += 1;
                continue;
            }
            if c == 't' && raw_next == Some('c') && at(2) == Some('h') {
                phones.push("q");
                k += 1;
                continue;
            }
            // Onset + vowel.
            let onset_len = [2usize, 1]
                .into_iter()
                .find(|&len| {
                    let s: String = (0..len).filter_map(&at).collect();
                    s.chars().count() == len && onset(&s).is_some()
                })
                .ok_or_else(|| {
                    self.error(
                        pos,
                        "not romaji: write the word in kana, or in Hepburn / Kunrei romaji",
                    )
                })?;
            let s: String = (0..onset_len).filter_map(&at).collect();
            let Some(v) = at(onset_len).and_then(vowel) else {
                return Err(self.error(
                    pos,
                    format!("not romaji: `{s}` needs a vowel after it (write the word in kana, or in Hepburn / Kunrei romaji)"),
                ));
            };
            let base = &v[..1];
            syllable(&s, base, &mut phones);
            if v.len() > 1
                && let Some(last) = phones.last_mut()
            {
                *last = v;
            }
            k += onset_len + 1;
        }
        let last_pos = run.last().map_or(0, |n| n.pos);
        let first_pos = run.first().map_or(0, |n| n.pos);
        self.word(first_pos);
        let w = self.word(last_pos);
        w.phones.extend(phones);
        Ok(())
    }
}

fn is_vowel_letter(c: char) -> bool {
    vowel(c).is_some()
}

fn vowel(c: char) -> Option<&'static str> {
    Some(match c {
        'a' => "a",
        'i' => "i",
        'u' => "u",
        'e' => "e",
        'o' => "o",
        'ā' => "a:",
        'ī' => "i:",
        'ū' => "u:",
        'ē' => "e:",
        'ō' => "o:",
        _ => return None,
    })
}

/// Romaji onsets (the letters before the vowel).
fn onset(s: &str) -> Option<()> {
    matches!(
        s,
        "k" | "g"
            | "s"
            | "z"
            | "j"
            | "t"
            | "d"
            | "n"
            | "h"
            | "f"
            | "b"
            | "p"
            | "m"
            | "y"
            | "r"
            | "w"
            | "v"
            | "ky"
            | "gy"
            | "sh"
            | "sy"
            | "zy"
            | "jy"
            | "ch"
            | "ty"
            | "cy"
            | "ts"
            | "dy"
            | "ny"
            | "hy"
            | "fy"
            | "by"
            | "py"
            | "my"
            | "ry"
            | "vy"
            | "kw"
            | "gw"
    )
    .then_some(())
}

/// Phones of romaji onset + short vowel `v` (`a i u e o`).
fn syllable(s: &str, v: &str, out: &mut Vec<&'static str>) {
    let vowel: &'static str = match v {
        "a" => "a",
        "i" => "i",
        "u" => "u",
        "e" => "e",
        _ => "o",
    };
    let i = vowel == "i";
    let cons: &[&'static str] = match s {
        "s" if i => &["sh"],
        "z" if i => &["j"],
        "t" if i => &["ch"],
        "t" if vowel == "u" => &["ts"],
        "h" if vowel == "u" => &["f"],
        "w" if vowel == "o" || vowel == "u" => &[],
        "y" if i => &[],
        "k" => &["k"],
        "g" => &["g"],
        "s" => &["s"],
        "z" => &["z"],
        "t" => &["t"],
        "d" => &["d"],
        "n" => &["n"],
        "h" => &["h"],
        "f" => &["f"],
        "b" | "v" => &["b"],
        "p" => &["p"],
        "m" => &["m"],
        "y" => &["y"],
        "r" => &["r"],
        "w" => &["w"],
        "j" | "zy" | "jy" => &["j"],
        "sh" | "sy" => &["sh"],
        "ch" | "ty" | "cy" => &["ch"],
        "ts" => &["ts"],
        "kw" => &["k", "w"],
        "gw" => &["g", "w"],
        // Palatal onsets before i are the plain consonant (き is `k i`).
        "ky" if i => &["k"],
        "gy" if i => &["g"],
        "ny" if i => &["n"],
        "hy" | "fy" if i => &["h"],
        "by" | "vy" if i => &["b"],
        "py" if i => &["p"],
        "my" if i => &["m"],
        "ry" if i => &["r"],
        "dy" if i => &["d"],
        "ky" => &["ky"],
        "gy" => &["gy"],
        "ny" => &["ny"],
        "hy" | "fy" => &["hy"],
        "by" | "vy" => &["by"],
        "py" => &["py"],
        "my" => &["my"],
        "ry" => &["ry"],
        "dy" => &["dy"],
        _ => &[],
    };
    out.extend_from_slice(cons);
    out.push(vowel);
}

// ---------------------------------------------------------------------------------------------
// The kana table

/// Phones of one kana on its own (hiragana; katakana are mapped to hiragana first).
fn kana_alone(c: char) -> &'static [&'static str] {
    match c {
        'あ' | 'ぁ' => &["a"],
        'い' | 'ぃ' | 'ゐ' => &["i"],
        'う' | 'ぅ' => &["u"],
        'え' | 'ぇ' | 'ゑ' => &["e"],
        'お' | 'ぉ' | 'を' => &["o"],
        'か' | 'ゕ' => &["k", "a"],
        'き' => &["k", "i"],
        'く' => &["k", "u"],
        'け' | 'ゖ' => &["k", "e"],
        'こ' => &["k", "o"],
        'が' => &["g", "a"],
        'ぎ' => &["g", "i"],
        'ぐ' => &["g", "u"],
        'げ' => &["g", "e"],
        'ご' => &["g", "o"],
        'さ' => &["s", "a"],
        'し' => &["sh", "i"],
        'す' => &["s", "u"],
        'せ' => &["s", "e"],
        'そ' => &["s", "o"],
        'ざ' => &["z", "a"],
        'じ' | 'ぢ' => &["j", "i"],
        'ず' | 'づ' => &["z", "u"],
        'ぜ' => &["z", "e"],
        'ぞ' => &["z", "o"],
        'た' => &["t", "a"],
        'ち' => &["ch", "i"],
        'つ' => &["ts", "u"],
        'て' => &["t", "e"],
        'と' => &["t", "o"],
        'だ' => &["d", "a"],
        'で' => &["d", "e"],
        'ど' => &["d", "o"],
        'な' => &["n", "a"],
        'に' => &["n", "i"],
        'ぬ' => &["n", "u"],
        'ね' => &["n", "e"],
        'の' => &["n", "o"],
        'は' => &["h", "a"],
        'ひ' => &["h", "i"],
        'ふ' => &["f", "u"],
        'へ' => &["h", "e"],
        'ほ' => &["h", "o"],
        'ば' => &["b", "a"],
        'び' => &["b", "i"],
        'ぶ' | 'ゔ' => &["b", "u"],
        'べ' => &["b", "e"],
        'ぼ' => &["b", "o"],
        'ぱ' => &["p", "a"],
        'ぴ' => &["p", "i"],
        'ぷ' => &["p", "u"],
        'ぺ' => &["p", "e"],
        'ぽ' => &["p", "o"],
        'ま' => &["m", "a"],
        'み' => &["m", "i"],
        'む' => &["m", "u"],
        'め' => &["m", "e"],
        'も' => &["m", "o"],
        'や' | 'ゃ' => &["y", "a"],
        'ゆ' | 'ゅ' => &["y", "u"],
        'よ' | 'ょ' => &["y", "o"],
        'ら' => &["r", "a"],
        'り' => &["r", "i"],
        'る' => &["r", "u"],
        'れ' => &["r", "e"],
        'ろ' => &["r", "o"],
        'わ' | 'ゎ' => &["w", "a"],
        'ん' => &["N"],
        'っ' => &["q"],
        // Unreachable for hiragana: the block is covered above.
        _ => &[],
    }
}

/// The palatal consonant a kana of the い column gives before ゃ ゅ ょ (and ぇ).
fn palatal(c: char) -> Option<&'static str> {
    Some(match c {
        'き' => "ky",
        'ぎ' => "gy",
        'し' => "sh",
        'じ' | 'ぢ' => "j",
        'ち' => "ch",
        'に' => "ny",
        'ひ' => "hy",
        'み' => "my",
        'り' => "ry",
        'び' => "by",
        'ぴ' => "py",
        _ => return None,
    })
}

/// Phones of `base` + a small kana that combines with it, or `None` when they do not combine.
fn combination(base: char, small: char) -> Option<&'static [&'static str]> {
    Some(match (base, small) {
        // ゃ ゅ ょ after the い column, and the loan-word palatals.
        (_, 'ゃ' | 'ゅ' | 'ょ') => {
            let cons = match base {
                'で' => "dy",
                'て' => "ch",
                'ふ' => "hy",
                'ゔ' => "by",
                _ => palatal(base)?,
            };
            return Some(palatal_syllable(cons, small));
        }
        (_, 'ぇ') if palatal(base).is_some() => return palatal(base).map(palatal_e),
        ('う', 'ぃ') => &["w", "i"],
        ('う', 'ぇ') => &["w", "e"],
        ('う', 'ぉ') => &["w", "o"],
        ('う', 'ぁ') => &["w", "a"],
        ('ゔ', 'ぁ') => &["b", "a"],
        ('ゔ', 'ぃ') => &["b", "i"],
        ('ゔ', 'ぇ') => &["b", "e"],
        ('ゔ', 'ぉ') => &["b", "o"],
        ('ふ', 'ぁ') => &["f", "a"],
        ('ふ', 'ぃ') => &["f", "i"],
        ('ふ', 'ぇ') => &["f", "e"],
        ('ふ', 'ぉ') => &["f", "o"],
        ('つ', 'ぁ') => &["ts", "a"],
        ('つ', 'ぃ') => &["ts", "i"],
        ('つ', 'ぇ') => &["ts", "e"],
        ('つ', 'ぉ') => &["ts", "o"],
        ('て', 'ぃ') => &["t", "i"],
        ('で', 'ぃ') => &["d", "i"],
        ('と', 'ぅ') => &["t", "u"],
        ('ど', 'ぅ') => &["d", "u"],
        ('す', 'ぃ') => &["s", "i"],
        ('ず', 'ぃ') => &["z", "i"],
        ('い', 'ぇ') => &["y", "e"],
        ('く', 'ぁ' | 'ゎ') => &["k", "w", "a"],
        ('く', 'ぃ') => &["k", "w", "i"],
        ('く', 'ぇ') => &["k", "w", "e"],
        ('く', 'ぉ') => &["k", "w", "o"],
        ('ぐ', 'ぁ' | 'ゎ') => &["g", "w", "a"],
        ('ぐ', 'ぃ') => &["g", "w", "i"],
        ('ぐ', 'ぇ') => &["g", "w", "e"],
        ('ぐ', 'ぉ') => &["g", "w", "o"],
        _ => return None,
    })
}

fn palatal_syllable(cons: &'static str, small: char) -> &'static [&'static str] {
    macro_rules! row {
        ($c:literal) => {
            match small {
                'ゃ' => &[$c, "a"],
                'ゅ' => &[$c, "u"],
                _ => &[$c, "o"],
            }
        };
    }
    match cons {
        "ky" => row!("ky"),
        "gy" => row!("gy"),
        "sh" => row!("sh"),
        "j" => row!("j"),
        "ch" => row!("ch"),
        "ny" => row!("ny"),
        "hy" => row!("hy"),
        "my" => row!("my"),
        "ry" => row!("ry"),
        "by" => row!("by"),
        "py" => row!("py"),
        _ => row!("dy"),
    }
}

fn palatal_e(cons: &'static str) -> &'static [&'static str] {
    match cons {
        "ky" => &["ky", "e"],
        "gy" => &["gy", "e"],
        "sh" => &["sh", "e"],
        "j" => &["j", "e"],
        "ch" => &["ch", "e"],
        "ny" => &["ny", "e"],
        "hy" => &["hy", "e"],
        "my" => &["my", "e"],
        "ry" => &["ry", "e"],
        "by" => &["by", "e"],
        _ => &["py", "e"],
    }
}

/// Appends the phones of kana `c` (and the small kana after it, where they combine); returns
/// whether the small kana was used.
fn kana_mora(c: char, small: Option<char>, out: &mut Vec<&'static str>) -> bool {
    if let Some(s) = small
        && let Some(ph) = combination(c, s)
    {
        out.extend_from_slice(ph);
        return true;
    }
    out.extend_from_slice(kana_alone(c));
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ph(text: &str) -> String {
        match parse(text, "t") {
            Ok(t) => t.phones_with_pauses().join(" "),
            Err(e) => format!("error: {e}"),
        }
    }

    #[test]
    fn basic_kana() {
        assert_eq!(ph("きょーわいいてんきだ"), "ky o: w a i i t e N k i d a");
        assert_eq!(ph("おおきい"), "o o k i i");
        assert_eq!(ph("これは"), "k o r e h a");
        assert_eq!(ph("を"), "o");
        assert_eq!(ph("かっぷ"), "k a q p u");
    }

    #[test]
    fn katakana_and_half_width() {
        assert_eq!(ph("ラーメン"), ph("らーめん"));
        assert_eq!(ph("ｶﾞｯｺｳ"), "g a q k o u");
        assert_eq!(ph("ﾊﾟﾝ"), "p a N");
        assert_eq!(ph("ｳﾞｧｲｵﾘﾝ"), "b a i o r i N");
        // Decomposed voicing marks (NFD, as in macOS file names).
        assert_eq!(ph("か\u{3099}"), "g a");
        assert_eq!(ph("ハ\u{309A}ン"), "p a N");
    }

    #[test]
    fn foreign_sounds() {
        assert_eq!(ph("ティ"), "t i");
        assert_eq!(ph("ディズニー"), "d i z u n i:");
        assert_eq!(ph("ファン"), "f a N");
        assert_eq!(ph("ウィ ウェ ウォ"), "w i w e w o");
        assert_eq!(ph("シェ チェ ジェ"), "sh e ch e j e");
        assert_eq!(ph("ツァ"), "ts a");
        assert_eq!(ph("ヴァ ヴ"), "b a b u");
        assert_eq!(ph("トゥ ドゥ"), "t u d u");
        assert_eq!(ph("デュ"), "dy u");
        assert_eq!(ph("ヷヸヹヺ"), "b a b i b e b o");
    }
}
