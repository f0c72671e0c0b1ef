//! Julius's traps, handled for the user (measured in `../shared/corpus`, README §2-3).
//!
//! - **Zero-run stripping.** By default Julius deletes every run of ≥ 16 samples equal to 0 or
//!   −32767 (`strip_zero()` in libsent/src/anlz/strip.c) and aligns what is left, so every time
//!   after a run is early by the run's length. Given the audio, [`repair_zero_strip`] finds the
//!   same runs and maps each time back onto the original timeline exactly.
//! - **Late bias.** The segmentation-kit's times run about 10-12 ms late (its +12.5 ms offset is
//!   not the frame-boundary midpoint); [`correct_late_bias`] subtracts [`JULIUS_LATE_BIAS_MS`].
//! - **Long transcripts.** A kit transcript line over 255 phones is cut silently, and a sentence
//!   holds at most 150 words (lines). [`julius_prep`] writes a zero-safe WAV (exact-zero runs
//!   dithered by ±1 LSB) and a transcript split into safe lines.

use crate::align::Alignment;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// Julius's `WINDOWLEN`: shorter invalid runs are kept.
pub const STRIP_MIN_RUN: usize = 16;

/// The kit's measured late bias on `../shared/corpus` with `-nostrip` (mean signed +10 to +12 ms
/// on the three well-aligned speakers; subtracting 10 ms brings it to +2 ms).
pub const JULIUS_LATE_BIAS_MS: f64 = 10.0;

/// Longest kit transcript line, in phones (Julius stores a word's length in an `unsigned char`).
pub const MAX_PHONES_PER_LINE: usize = 255;

/// Julius's limit of words per sentence; each kit transcript line is one word.
pub const MAX_WORDS: usize = 150;

/// A run of samples Julius deletes: original sample index and length.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ZeroRun {
    pub start: usize,
    pub len: usize,
}

/// Samples Julius treats as invalid.
fn invalid(s: i16) -> bool {
    s == 0 || s == -32767
}

/// The runs Julius's `strip_zero()` deletes from these samples (mixed 0 / −32767 runs count as
/// one run, as in Julius).
pub fn find_zero_runs(samples: &[i16]) -> Vec<ZeroRun> {
    let mut f = ZeroRunFinder::default();
    f.push(samples);
    f.finish()
}

/// [`find_zero_runs`] fed block by block.
#[derive(Debug, Clone, Default)]
pub struct ZeroRunFinder {
    pos: usize,
    start: Option<usize>,
    out: Vec<ZeroRun>,
}

impl ZeroRunFinder {
    /// The next samples.
    pub fn push(&mut self, samples: &[i16]) {
        for &s in samples {
            match (invalid(s), self.start) {
                (true, None) => self.start = Some(self.pos),
                (false, Some(b)) => {
                    if self.pos - b >= STRIP_MIN_RUN {
                        self.out.push(ZeroRun {
                            start: b,
                            len: self.pos - b,
                        });
                    }
                    self.start = None;
                }
                _ => {}
            }
            self.pos += 1;
        }
    }

    /// The runs of everything pushed.
    pub fn finish(mut self) -> Vec<ZeroRun> {
        if let Some(b) = self.start
            && self.pos - b >= STRIP_MIN_RUN
        {
            self.out.push(ZeroRun {
                start: b,
                len: self.pos - b,
            });
        }
        self.out
    }
}

/// What a zero-strip repair did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RepairReport {
    /// Runs Julius deleted.
    pub runs: usize,
    /// Samples Julius deleted in all.
    pub samples_removed: usize,
    /// Largest correction applied to a time, seconds.
    pub max_shift_s: f64,
}

/// Maps a time on Julius's stripped timeline back to the original audio.
///
/// A time exactly at a deleted run stays before it (the run is silence: a boundary there belongs
/// to its start), so a first segment starting at 0 still starts at 0.
pub fn unstrip_time(t: f64, runs: &[ZeroRun], sample_rate: u32) -> f64 {
    let sr = f64::from(sample_rate);
    let s = t * sr;
    let mut removed = 0usize;
    for r in runs {
        // Where the run sat in the stripped signal.
        let at = (r.start - removed) as f64;
        if at < s - 1e-6 {
            removed += r.len;
        } else {
            break;
        }
    }
    (s + removed as f64) / sr
}

/// Puts back the time Julius's zero stripping deleted, given the audio Julius was fed (16-bit
/// samples). Works for kit `.lab` and `-palign` input alike (both are on the stripped timeline).
pub fn repair_zero_strip(
    al: &mut Alignment,
    samples_i16: &[i16],
    sample_rate: u32,
) -> RepairReport {
    let runs = find_zero_runs(samples_i16);
    repair_with_runs(al, &runs, sample_rate)
}

/// [`repair_zero_strip`] reading the samples from the 16-bit WAV Julius was given.
pub fn repair_zero_strip_wav(al: &mut Alignment, wav: &Path) -> Result<RepairReport> {
    let (samples, rate) = read_i16(wav)?;
    Ok(repair_zero_strip(al, &samples, rate))
}

/// [`repair_zero_strip`] with the runs already known (from the audio or a Julius log's
/// `Warning: strip: sample A-B` lines, see [`runs_from_log`]).
pub fn repair_with_runs(al: &mut Alignment, runs: &[ZeroRun], sample_rate: u32) -> RepairReport {
    let mut report = RepairReport {
        runs: runs.len(),
        samples_removed: runs.iter().map(|r| r.len).sum(),
        max_shift_s: 0.0,
    };
    if runs.is_empty() || sample_rate == 0 {
        return report;
    }
    for s in &mut al.segments {
        let a = unstrip_time(s.start, runs, sample_rate);
        let b = unstrip_time(s.end, runs, sample_rate);
        report.max_shift_s = report.max_shift_s.max(a - s.start).max(b - s.end);
        s.start = a;
        s.end = b;
    }
    report
}

/// Reads the 16-bit samples of a WAV file (first channel) for [`repair_zero_strip`].
pub fn read_i16(path: &Path) -> Result<(Vec<i16>, u32)> {
    let audio_err = |m: String| Error::Audio {
        path: path.to_path_buf(),
        message: m,
    };
    let reader = hound::WavReader::open(path).map_err(|e| audio_err(e.to_string()))?;
    let spec = reader.spec();
    if spec.sample_format != hound::SampleFormat::Int || spec.bits_per_sample != 16 {
        return Err(audio_err(format!(
            "Julius reads 16-bit PCM; this file is {}-bit {:?} (run julius-prep first)",
            spec.bits_per_sample, spec.sample_format
        )));
    }
    let ch = usize::from(spec.channels.max(1));
    let mut out = Vec::with_capacity(reader.len() as usize / ch);
    for (i, s) in reader.into_samples::<i16>().enumerate() {
        let s = s.map_err(|e| audio_err(e.to_string()))?;
        if i % ch == 0 {
            out.push(s);
        }
    }
    Ok((out, spec.sample_rate))
}

/// Zero runs from Julius's own messages (`Warning: strip: sample A-B has zero value, stripped`).
pub fn runs_from_log(text: &str) -> Vec<ZeroRun> {
    text.lines()
        .filter_map(|l| {
            let rest = l.trim().strip_prefix("Warning: strip: sample ")?;
            let range = rest.split_whitespace().next()?;
            let (a, b) = range.split_once('-')?;
            let (a, b) = (a.parse::<usize>().ok()?, b.parse::<usize>().ok()?);
            (b >= a).then_some(ZeroRun {
                start: a,
                len: b - a + 1,
            })
        })
        .collect()
}

/// True when every time is on the segmentation-kit's grid (10 ms frames + 12.5 ms, or 0): the
/// alignment came out of the kit (or a `-palign` log) rather than from a person or another tool.
pub fn looks_like_kit(al: &Alignment) -> bool {
    let on_grid = |t: f64| {
        if t == 0.0 {
            return true;
        }
        let f = (t * 1000.0 - 12.5) / 10.0;
        f >= -1e-6 && (f - f.round()).abs() < 1e-4
    };
    al.segments.len() >= 2
        && al
            .segments
            .iter()
            .all(|s| on_grid(s.start) && on_grid(s.end))
}

/// Subtracts the kit's late bias (ms) from every time; a first start at 0 stays at 0.
pub fn correct_late_bias(al: &mut Alignment, bias_ms: f64) {
    let d = bias_ms / 1000.0;
    for s in &mut al.segments {
        if s.start > 0.0 {
            s.start = (s.start - d).max(0.0);
        }
        s.end = (s.end - d).max(s.start);
    }
    al.segments.retain(|s| s.end > s.start);
}

/// What [`julius_prep`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct PrepReport {
    /// The zero-safe 16 kHz mono 16-bit WAV.
    pub wav: PathBuf,
    /// The transcript, one safe line per kit word.
    pub transcript: PathBuf,
    /// Invalid-sample runs broken up by dither.
    pub runs_dithered: usize,
    /// Samples changed (each by one LSB).
    pub samples_changed: usize,
    /// Lines written.
    pub lines: usize,
    /// Most phones on one line (an upper estimate from the kana).
    pub max_phones_per_line: usize,
    pub warnings: Vec<String>,
}

/// Writes `OUT_DIR/<name>.wav` (zero-safe, 16 kHz mono 16-bit) and `OUT_DIR/<name>.txt` (the
/// transcript in lines of ≤ 255 phones, at most 150 lines), so the kit neither drifts nor cuts.
///
/// `<name>` is the audio's file stem with dots replaced by `_`: the kit cuts basenames at the
/// first dot.
pub fn julius_prep(audio: &Path, transcript: &Path, out_dir: &Path) -> Result<PrepReport> {
    let mut warnings = Vec::new();
    let (mut samples, rate) = samples_16k(audio, &mut warnings)?;
    let (runs_dithered, samples_changed) = dither_invalid_runs(&mut samples);
    let text = std::fs::read_to_string(transcript).map_err(|source| Error::Io {
        path: transcript.to_path_buf(),
        source,
    })?;
    let (lines, max_phones) =
        split_transcript(&text, MAX_PHONES_PER_LINE, transcript, &mut warnings)?;
    std::fs::create_dir_all(out_dir).map_err(|source| Error::Io {
        path: out_dir.to_path_buf(),
        source,
    })?;
    let stem = audio
        .file_stem()
        .map(|s| s.to_string_lossy().replace('.', "_"))
        .unwrap_or_else(|| "audio".into());
    if audio
        .file_stem()
        .is_some_and(|s| s.to_string_lossy().contains('.'))
    {
        warnings.push(format!(
            "{}: the kit cuts names at the first dot; writing `{stem}`",
            audio.display()
        ));
    }
    let wav = out_dir.join(format!("{stem}.wav"));
    let txt = out_dir.join(format!("{stem}.txt"));
    write_wav(&wav, &samples, rate)?;
    let mut body = lines.join("\n");
    body.push('\n');
    crate::align::write_text_atomic(&txt, body.as_bytes())?;
    Ok(PrepReport {
        wav,
        transcript: txt,
        runs_dithered,
        samples_changed,
        lines: lines.len(),
        max_phones_per_line: max_phones,
        warnings,
    })
}

/// The audio as 16 kHz mono 16-bit samples: a 16-bit 16 kHz WAV is kept bit-exact (first channel
/// when mixed down is not wanted: channels are averaged), anything else is decoded, resampled
/// and rounded.
fn samples_16k(audio: &Path, warnings: &mut Vec<String>) -> Result<(Vec<i16>, u32)> {
    if let Ok(reader) = hound::WavReader::open(audio) {
        let spec = reader.spec();
        if spec.sample_format == hound::SampleFormat::Int
            && spec.bits_per_sample == 16
            && spec.sample_rate == 16_000
            && spec.channels == 1
        {
            return read_i16(audio);
        }
    }
    let a = crate::audio::read_audio(audio)?;
    let a = if a.sample_rate == 16_000 {
        a
    } else {
        warnings.push(format!(
            "{}: resampled from {} Hz to 16000 Hz for Julius",
            audio.display(),
            a.sample_rate
        ));
        a.resampled(16_000)?
    };
    let s = a
        .samples
        .iter()
        .map(|x| (f64::from(*x) * 32767.0).round().clamp(-32768.0, 32767.0) as i16)
        .collect();
    Ok((s, 16_000))
}

/// Breaks every run Julius would strip: zeros become ±1 (a fixed pseudo-random sign pattern, so
/// the output is reproducible), −32767 becomes −32766. Returns (runs, samples changed).
pub fn dither_invalid_runs(samples: &mut [i16]) -> (usize, usize) {
    let runs = find_zero_runs(samples);
    let mut changed = 0;
    let mut state: u32 = 0x9E37_79B9;
    for r in &runs {
        for s in &mut samples[r.start..r.start + r.len] {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            *s = if *s == 0 {
                if state & 1 == 0 { 1 } else { -1 }
            } else {
                -32766
            };
            changed += 1;
        }
    }
    (runs.len(), changed)
}

fn write_wav(path: &Path, samples: &[i16], rate: u32) -> Result<()> {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate: rate,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut bytes = std::io::Cursor::new(Vec::with_capacity(samples.len() * 2 + 44));
    {
        let mut w = hound::WavWriter::new(&mut bytes, spec).map_err(|e| Error::Audio {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        for &s in samples {
            w.write_sample(s).map_err(|e| Error::Audio {
                path: path.to_path_buf(),
                message: e.to_string(),
            })?;
        }
        w.finalize().map_err(|e| Error::Audio {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    }
    crate::align::write_text_atomic(path, &bytes.into_inner())
}

/// One piece of a transcript: text, phones it makes, and whether a line may end after it.
struct Unit {
    text: String,
    phones: usize,
    /// How good a line end after this unit is: 2 after a pause (`sp`) or punctuation, 1 at a
    /// word end (a space the user wrote), 0 between morae.
    rank: u8,
    /// The original transcript has a line end here: always break.
    forced: bool,
}

/// Phones a kana makes in the kit (`yomi2voca`): consonant + vowel, a vowel alone, `N`, `q`;
/// small kana and `ー` only change the previous phone. An upper estimate for unknown text.
fn kana_phones(c: char) -> Option<usize> {
    let c = if ('\u{30A1}'..='\u{30F6}').contains(&c) {
        char::from_u32(c as u32 - 0x60).unwrap_or(c)
    } else {
        c
    };
    match c {
        'あ' | 'い' | 'う' | 'え' | 'お' | 'ん' | 'っ' => Some(1),
        'ゃ' | 'ゅ' | 'ょ' | 'ぁ' | 'ぃ' | 'ぅ' | 'ぇ' | 'ぉ' | 'ゎ' | 'ー' | 'ゔ' => {
            Some(0)
        }
        '\u{3041}'..='\u{3096}' => Some(2),
        _ => None,
    }
}

fn is_punct(c: char) -> bool {
    matches!(
        c,
        '、' | '。' | '，' | '．' | '！' | '？' | '!' | '?' | ',' | '.' | '・' | '「' | '」'
    )
}

fn units(text: &str) -> Vec<Unit> {
    let mut out: Vec<Unit> = Vec::new();
    for line in text.lines() {
        for word in line.split_whitespace() {
            let ascii = word.chars().all(|c| c.is_ascii_alphanumeric() || c == ':');
            if ascii {
                // A phone written out (`sp`, or a phoneme transcript `ky o: w a`).
                out.push(Unit {
                    text: format!("{word} "),
                    phones: 1,
                    rank: if word == "sp" { 2 } else { 1 },
                    forced: false,
                });
                continue;
            }
            let mut cur = String::new();
            let mut ph = 0;
            for c in word.chars() {
                if is_punct(c) {
                    if let Some(u) = out.last_mut().filter(|_| cur.is_empty()) {
                        u.rank = 2;
                    } else if !cur.is_empty() {
                        out.push(Unit {
                            text: std::mem::take(&mut cur),
                            phones: ph,
                            rank: 2,
                            forced: false,
                        });
                        ph = 0;
                    }
                    continue;
                }
                let p = kana_phones(c).unwrap_or(2);
                // Small kana and ー belong to the mora before them: never break before them.
                if p > 0 && !cur.is_empty() {
                    out.push(Unit {
                        text: std::mem::take(&mut cur),
                        phones: ph,
                        rank: 0,
                        forced: false,
                    });
                    ph = 0;
                }
                cur.push(c);
                ph += p;
            }
            if !cur.is_empty() {
                out.push(Unit {
                    text: cur,
                    phones: ph,
                    rank: 0,
                    forced: false,
                });
            }
            // Word boundaries inside a line are spaces the user wrote: keep them.
            if let Some(u) = out.last_mut() {
                u.text.push(' ');
                u.rank = u.rank.max(1);
            }
        }
        if let Some(u) = out.last_mut() {
            u.forced = true;
        }
    }
    out
}

/// Splits a transcript into kit lines of at most `max_phones`, breaking at the user's line ends,
/// then at pauses and punctuation, then between morae. Returns the lines and the most phones on
/// one.
pub fn split_transcript(
    text: &str,
    max_phones: usize,
    path: &Path,
    warnings: &mut Vec<String>,
) -> Result<(Vec<String>, usize)> {
    if text.chars().any(is_punct) {
        warnings.push(format!(
            "{}: punctuation removed (the kit's yomi2voca does not read it); put ` sp ` where the speaker pauses",
            path.display()
        ));
    }
    let us = units(text);
    if us.iter().all(|u| u.phones == 0) {
        return Err(crate::align::err(path, 0, "the transcript is empty"));
    }
    let max_phones = max_phones.max(2);
    let mut lines: Vec<String> = Vec::new();
    let mut i = 0;
    while i < us.len() {
        // Take units while they fit; remember the last good break.
        let mut n = 0;
        let mut j = i;
        let mut best = [None, None, None];
        while j < us.len() && n + us[j].phones <= max_phones {
            n += us[j].phones;
            j += 1;
            best[usize::from(us[j - 1].rank.min(2))] = Some(j);
            if us[j - 1].forced {
                break;
            }
        }
        if j == i {
            // A single unit longer than a line cannot happen with kana (≤ 2 phones), but a
            // pathological limit could force it: take it alone.
            j = i + 1;
        } else if j < us.len() && !us[j - 1].forced && us[j - 1].rank < 2 {
            // Break at the last pause, else the last word end, if that leaves the line at least
            // half full.
            let half =
                |b: &usize| us[i..*b].iter().map(|u| u.phones).sum::<usize>() * 2 >= max_phones;
            if let Some(b) = best[2].filter(half).or(best[1].filter(half)) {
                j = b;
            }
        }
        let line: String = us[i..j].iter().map(|u| u.text.as_str()).collect();
        let line = line.split_whitespace().collect::<Vec<_>>().join(" ");
        if !line.is_empty() {
            lines.push(line);
        }
        i = j;
    }
    if lines.len() > MAX_WORDS {
        return Err(crate::align::err(
            path,
            0,
            &format!(
                "the transcript needs {} lines but Julius aligns at most {MAX_WORDS} words per file: split the audio",
                lines.len()
            ),
        ));
    }
    let max = lines
        .iter()
        .map(|l| units(l).iter().map(|u| u.phones).sum::<usize>())
        .max()
        .unwrap_or(0);
    Ok((lines, max))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::align::{Format, Segment};

    #[test]
    fn runs_follow_julius_rules() {
        let mut s = vec![5i16; 100];
        for v in &mut s[10..25] {
            *v = 0; // 15: kept
        }
        for v in &mut s[30..46] {
            *v = 0; // 16: stripped
        }
        for v in &mut s[50..70] {
            *v = -32767;
        }
        s[60] = 0; // mixed run counts as one
        for v in &mut s[84..] {
            *v = 0; // trailing run
        }
        assert_eq!(
            find_zero_runs(&s),
            vec![
                ZeroRun { start: 30, len: 16 },
                ZeroRun { start: 50, len: 20 },
                ZeroRun { start: 84, len: 16 }
            ]
        );
        let (r, c) = dither_invalid_runs(&mut s);
        assert_eq!((r, c), (3, 52));
        assert!(find_zero_runs(&s).is_empty());
        assert!(s.iter().all(|v| [5, 0, 1, -1, -32766].contains(v)));
    }

    #[test]
    fn unstrip_is_exact_inverse() {
        let runs = [
            ZeroRun {
                start: 0,
                len: 16000,
            },
            ZeroRun {
                start: 20000,
                len: 8000,
            },
        ];
        let sr = 16000;
        assert_eq!(unstrip_time(0.0, &runs, sr), 0.0);
        assert!((unstrip_time(0.1, &runs, sr) - 1.1).abs() < 1e-12);
        // 4000 stripped samples = run 2's position; just after it, both runs are back.
        assert!((unstrip_time(0.25, &runs, sr) - 0.25).abs() > 0.9);
        assert!((unstrip_time(0.26, &runs, sr) - (0.26 + 1.5)).abs() < 1e-12);
        let mut al = Alignment {
            segments: vec![Segment {
                start: 0.0,
                end: 0.3,
                phone: "silB".into(),
                line: 1,
            }],
            format: Format::Lab,
            warnings: vec![],
        };
        let rep = repair_with_runs(&mut al, &runs, sr);
        assert_eq!(rep.samples_removed, 24000);
        assert_eq!(al.segments[0].start, 0.0);
        assert!((al.segments[0].end - 1.8).abs() < 1e-12);
    }

    #[test]
    fn log_runs_and_bias() {
        let runs =
            runs_from_log("Warning: strip: sample 0-16002 has zero value, stripped\nSTAT: x\n");
        assert_eq!(
            runs,
            vec![ZeroRun {
                start: 0,
                len: 16003
            }]
        );
        let mut al = Alignment {
            segments: vec![
                Segment {
                    start: 0.0,
                    end: 0.2425,
                    phone: "silB".into(),
                    line: 1,
                },
                Segment {
                    start: 0.2425,
                    end: 0.3325,
                    phone: "ky".into(),
                    line: 2,
                },
            ],
            format: Format::Lab,
            warnings: vec![],
        };
        correct_late_bias(&mut al, 10.0);
        assert_eq!(al.segments[0].start, 0.0);
        assert!((al.segments[1].start - 0.2325).abs() < 1e-12);
    }

    #[test]
    fn transcript_lines_stay_under_the_limit() {
        let p = Path::new("t.txt");
        let mut w = Vec::new();
        let text = "ままがぱんおたべるのー sp いもーとわぼんやりみていた\n".repeat(12);
        let (lines, max) =
            split_transcript(&text.replace('\n', " "), 30, p, &mut w).expect("split");
        assert!(max <= 30, "{max} {lines:?}");
        assert!(lines.len() > 1);
        // Nothing lost, nothing added.
        let joined: String = lines.concat().split_whitespace().collect();
        let orig: String = text.split_whitespace().collect();
        assert_eq!(joined, orig);
        // Breaks prefer the pauses.
        assert!(
            lines.iter().filter(|l| l.ends_with("sp")).count() >= lines.len() / 2,
            "{lines:?}"
        );
        // Small kana stay with their mora.
        assert!(
            lines
                .iter()
                .all(|l| !l.starts_with(['ゃ', 'ゅ', 'ょ', 'ー']))
        );
        let (one, _) = split_transcript("きょーわいいてんきだ", 255, p, &mut w).expect("short");
        assert_eq!(one, vec!["きょーわいいてんきだ"]);
        assert!(split_transcript("あ".repeat(40000).as_str(), 255, p, &mut w).is_err());
    }
}
