//! Praat TextGrid text files: long, short and chronological forms, read with Praat's own rule.
//!
//! Praat reads only free-standing tokens (numbers, `"…"` strings with `""` for a quote and
//! newlines allowed, `<exists>`/`<absent>` flags); everything else, such as `xmin =` or
//! `item [1]:`, is a comment, as is the rest of a line after `!`. Consuming tokens in order reads
//! the long and short forms (and anything in between) the same way.
//!
//! **Rejected, with the line, as Praat rejects them**: text straight after a string's closing
//! quote (`"a"b`: an undoubled quote inside the text, which would otherwise cut the label short),
//! and a number that is not one where a number is read (`size = 3x`, `xmin = 1.2.3`, `-inf`:
//! Praat's "extra text after number"), so no count or time is silently taken from the next
//! number in the file.
//!
//! **Accepted although Praat would not**, because it loses nothing:
//! - a count or tier number written as a real with no fraction (`2.0`, `1e2`);
//! - `-0` (read as 0), a byte-order mark, CR or CRLF line ends, form feeds;
//! - a file that ends after the last tier (trailing tokens of the long and short forms are not
//!   read), and a header whose file type only starts with `ooTextFile` (`ooTextFile short`);
//! - intervals out of time order, overlapping or with gaps: the alignment checks
//!   (`Alignment::validate`) report those with their lines.
//!
//! **Stricter than Praat**: a word that looks like a number (starts with a digit, `+`, `-` or
//! `.` after a space) where a string is read is skipped as Praat skips it, but a number where a
//! string is read is an error ("expected … (a quoted string)") rather than skipped; a string
//! must start after a space or a line end (`x="a"` is not read as a string).

use super::{Alignment, Format, Segment, err};
use crate::Result;
use std::path::Path;

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Str(String),
    Flag(bool),
    /// A free-standing word that starts like a number but is not a finite one.
    Bad(String),
}

/// Splits a TextGrid into `(token, 1-based line)`.
fn tokenize(text: &str, path: &Path) -> Result<Vec<(Tok, usize)>> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    let mut line = 1;
    let mut at_gap = true; // previous byte was start of file, a line end or a space
    while i < b.len() {
        let c = b[i];
        if c == b'\n' || c == b'\r' {
            if c == b'\n' || b.get(i + 1) != Some(&b'\n') {
                line += 1;
            }
            i += 1;
            at_gap = true;
            continue;
        }
        if c == b' ' || c == b'\t' || c == 0x0c {
            i += 1;
            at_gap = true;
            continue;
        }
        if c == b'!' {
            while i < b.len() && b[i] != b'\n' && b[i] != b'\r' {
                i += 1;
            }
            continue;
        }
        if c == b'"' && at_gap {
            let start_line = line;
            let mut s = String::new();
            let mut j = i + 1;
            loop {
                let Some(rel) = text[j..].find('"') else {
                    return Err(err(path, start_line, "string never closed (missing `\"`)"));
                };
                s.push_str(&text[j..j + rel]);
                j += rel + 1;
                if b.get(j) == Some(&b'"') {
                    s.push('"');
                    j += 1;
                } else {
                    break;
                }
            }
            line += s.matches('\n').count() + s.matches('\r').count() - s.matches("\r\n").count();
            if let Some(&after) = b.get(j)
                && !matches!(after, b' ' | b'\t' | b'\n' | b'\r' | 0x0c)
            {
                let rest: String = text[j..]
                    .chars()
                    .take_while(|c| !c.is_whitespace())
                    .take(20)
                    .collect();
                return Err(err(
                    path,
                    line,
                    &format!(
                        "text `{rest}` right after the closing quote of \"{}\": a quote inside a string is written twice (\"\")",
                        s.chars().take(40).collect::<String>()
                    ),
                ));
            }
            out.push((Tok::Str(s.replace("\r\n", "\n")), start_line));
            i = j;
            at_gap = false;
            continue;
        }
        // A bare word: a number, a flag, or a comment word.
        let mut j = i;
        while j < b.len() && !matches!(b[j], b' ' | b'\t' | b'\n' | b'\r' | 0x0c) {
            j += 1;
        }
        let word = &text[i..j];
        if at_gap {
            match word {
                "<exists>" => out.push((Tok::Flag(true), line)),
                "<absent>" => out.push((Tok::Flag(false), line)),
                w if w
                    .bytes()
                    .next()
                    .is_some_and(|c| c.is_ascii_digit() || matches!(c, b'-' | b'+' | b'.')) =>
                {
                    match w.parse::<f64>() {
                        Ok(v) if v.is_finite() => {
                            out.push((Tok::Num(if v == 0.0 { 0.0 } else { v }), line));
                        }
                        _ => out.push((Tok::Bad(w.to_owned()), line)),
                    }
                }
                _ => {}
            }
        }
        i = j;
        at_gap = false;
    }
    Ok(out)
}

struct Tier {
    name: String,
    line: usize,
    points: bool,
    items: Vec<Segment>,
}

struct Cursor<'a> {
    toks: &'a [(Tok, usize)],
    pos: usize,
    path: &'a Path,
}

impl Cursor<'_> {
    fn last_line(&self) -> usize {
        self.toks
            .get(self.pos.min(self.toks.len().saturating_sub(1)))
            .map_or(0, |t| t.1)
    }

    fn num(&mut self, what: &str) -> Result<(f64, usize)> {
        match self.toks.get(self.pos) {
            Some((Tok::Num(v), l)) => {
                self.pos += 1;
                Ok((*v, *l))
            }
            Some((Tok::Bad(w), l)) => Err(err(
                self.path,
                *l,
                &format!("`{w}` is not a number (reading {what})"),
            )),
            Some((_, l)) => Err(err(self.path, *l, &format!("expected {what} (a number)"))),
            None => Err(err(
                self.path,
                self.last_line(),
                &format!("file ends where {what} was expected (truncated?)"),
            )),
        }
    }

    fn string(&mut self, what: &str) -> Result<(String, usize)> {
        // Praat looks for the opening quote and passes over number-like words on the way.
        while let Some((Tok::Bad(_), _)) = self.toks.get(self.pos) {
            self.pos += 1;
        }
        match self.toks.get(self.pos) {
            Some((Tok::Str(s), l)) => {
                self.pos += 1;
                Ok((s.clone(), *l))
            }
            Some((_, l)) => Err(err(
                self.path,
                *l,
                &format!("expected {what} (a quoted string)"),
            )),
            None => Err(err(
                self.path,
                self.last_line(),
                &format!("file ends where {what} was expected (truncated?)"),
            )),
        }
    }

    fn count(&mut self, what: &str) -> Result<usize> {
        let (v, l) = self.num(what)?;
        if v < 0.0 || v.fract() != 0.0 || v > 1e8 {
            return Err(err(self.path, l, &format!("{what} {v} is not a count")));
        }
        Ok(v as usize)
    }
}

pub(super) fn parse(text: &str, path: &Path, tier: Option<&str>) -> Result<Alignment> {
    let first = text.trim_start_matches('\u{feff}').trim_start();
    if first.starts_with("ooBinaryFile") || first.starts_with("\"ooBinaryFile") {
        return Err(err(
            path,
            1,
            "binary TextGrid: save it as a text file in Praat (Save as text file…)",
        ));
    }
    let toks = tokenize(text, path)?;
    let mut c = Cursor {
        toks: &toks,
        pos: 0,
        path,
    };
    let (kind, l) = c.string("the file type")?;
    let tiers = if kind == "Praat chronological TextGrid text file" {
        chronological(&mut c)?
    } else {
        if !kind.starts_with("ooTextFile") {
            return Err(err(
                path,
                l,
                "not a TextGrid: the file does not start with \"ooTextFile\"",
            ));
        }
        let (class, l) = c.string("the object class")?;
        if class != "TextGrid" {
            return Err(err(
                path,
                l,
                &format!("object class is \"{class}\", not \"TextGrid\""),
            ));
        }
        c.num("the grid's xmin")?;
        c.num("the grid's xmax")?;
        match c.toks.get(c.pos) {
            Some((Tok::Flag(true), _)) => c.pos += 1,
            Some((Tok::Flag(false), l)) => return Err(err(path, *l, "the TextGrid has no tiers")),
            Some((_, l)) => return Err(err(path, *l, "expected <exists> before the tiers")),
            None => return Err(err(path, c.last_line(), "file ends before the tiers")),
        }
        let n = c.count("the number of tiers")?;
        let mut tiers = Vec::new();
        for _ in 0..n {
            tiers.push(tier_block(&mut c)?);
        }
        tiers
    };
    select(tiers, path, tier)
}

fn tier_block(c: &mut Cursor) -> Result<Tier> {
    let (class, line) = c.string("the tier class")?;
    let points = match class.as_str() {
        "IntervalTier" => false,
        "TextTier" => true,
        other => {
            return Err(err(
                c.path,
                line,
                &format!("unknown tier class \"{other}\""),
            ));
        }
    };
    let (name, _) = c.string("the tier name")?;
    c.num("the tier's xmin")?;
    c.num("the tier's xmax")?;
    let n = c.count("the number of intervals")?;
    let mut items = Vec::with_capacity(n.min(100_000));
    for _ in 0..n {
        let (start, l) = c.num("an interval's xmin")?;
        let end = if points {
            start
        } else {
            c.num("an interval's xmax")?.0
        };
        let (text, _) = c.string("an interval's text")?;
        items.push(Segment {
            start,
            end,
            phone: text,
            line: l,
        });
    }
    Ok(Tier {
        name,
        line,
        points,
        items,
    })
}

/// `"Praat chronological TextGrid text file"`, xmin xmax, nTiers, the tier headers
/// (`class name xmin xmax`), then entries in time order: `tier xmin xmax "text"` for interval
/// tiers, `tier time "mark"` for point tiers.
fn chronological(c: &mut Cursor) -> Result<Vec<Tier>> {
    c.num("the grid's xmin")?;
    c.num("the grid's xmax")?;
    let n = c.count("the number of tiers")?;
    let mut tiers = Vec::new();
    for _ in 0..n {
        let (class, line) = c.string("the tier class")?;
        let points = match class.as_str() {
            "IntervalTier" => false,
            "TextTier" => true,
            other => {
                return Err(err(
                    c.path,
                    line,
                    &format!("unknown tier class \"{other}\""),
                ));
            }
        };
        let (name, _) = c.string("the tier name")?;
        c.num("the tier's xmin")?;
        c.num("the tier's xmax")?;
        tiers.push(Tier {
            name,
            line,
            points,
            items: Vec::new(),
        });
    }
    while c.pos < c.toks.len() {
        let (k, l) = c.num("a tier number")?;
        let idx = k as usize;
        if k.fract() != 0.0 || idx == 0 || idx > tiers.len() {
            return Err(err(c.path, l, &format!("tier number {k} does not exist")));
        }
        let t = &mut tiers[idx - 1];
        let (start, _) = c.num("an entry's time")?;
        let end = if t.points {
            start
        } else {
            c.num("an interval's xmax")?.0
        };
        let (text, _) = c.string("an entry's text")?;
        t.items.push(Segment {
            start,
            end,
            phone: text,
            line: l,
        });
    }
    Ok(tiers)
}

fn is_phone_tier(name: &str) -> bool {
    let n = name.trim().to_lowercase();
    let base = n.rsplit(" - ").next().unwrap_or(&n);
    matches!(
        base,
        "phones" | "phone" | "phoneme" | "phonemes" | "segments" | "phon"
    )
}

fn select(tiers: Vec<Tier>, path: &Path, want: Option<&str>) -> Result<Alignment> {
    let p = path.display();
    let names = || {
        tiers
            .iter()
            .map(|t| format!("\"{}\"", t.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut warnings = Vec::new();
    let idx = match want {
        Some(w) => tiers
            .iter()
            .position(|t| t.name == w)
            .or_else(|| {
                tiers
                    .iter()
                    .position(|t| t.name.ends_with(&format!(" - {w}")))
            })
            .or_else(|| tiers.iter().position(|t| t.name.eq_ignore_ascii_case(w)))
            .ok_or_else(|| {
                err(
                    path,
                    0,
                    &format!("no tier named \"{w}\" (tiers: {})", names()),
                )
            })?,
        None => {
            let intervals: Vec<usize> = (0..tiers.len()).filter(|&i| !tiers[i].points).collect();
            match intervals
                .iter()
                .copied()
                .find(|&i| is_phone_tier(&tiers[i].name))
            {
                Some(i) => i,
                None => match intervals.as_slice() {
                    [] => return Err(err(path, 0, "the TextGrid has no interval tier")),
                    [only] => *only,
                    [first, ..] => {
                        warnings.push(format!(
                            "{p}:{}: no tier named \"phones\"; using the first interval tier \"{}\" (tiers: {}; choose with --tier)",
                            tiers[*first].line,
                            tiers[*first].name,
                            names()
                        ));
                        *first
                    }
                },
            }
        }
    };
    let t = &tiers[idx];
    if t.points {
        return Err(err(
            path,
            t.line,
            &format!(
                "tier \"{}\" is a point tier; a phone tier holds intervals",
                t.name
            ),
        ));
    }
    if t.items.is_empty() {
        return Err(err(path, t.line, &format!("tier \"{}\" is empty", t.name)));
    }
    Ok(Alignment {
        segments: t.items.clone(),
        format: Format::TextGrid,
        warnings,
    })
}

pub(super) fn sniff(text: &str) -> bool {
    let t = text.trim_start_matches('\u{feff}').trim_start();
    t.starts_with("File type = \"ooTextFile")
        || t.starts_with("\"ooTextFile")
        || t.starts_with("\"Praat chronological TextGrid")
        || t.starts_with("ooBinaryFile")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokenizer_follows_praat() {
        let p = Path::new("t");
        let toks = tokenize(
            "xmin = -0 \nx = \"a\"\"b\nc\" ! \"no\"\n<exists> 1e-3 x1 2",
            p,
        )
        .expect("tokens");
        let v: Vec<Tok> = toks.iter().map(|t| t.0.clone()).collect();
        assert_eq!(
            v,
            vec![
                Tok::Num(0.0),
                Tok::Str("a\"b\nc".into()),
                Tok::Flag(true),
                Tok::Num(1e-3),
                Tok::Num(2.0)
            ]
        );
        assert_eq!(toks[2].1, 4, "line counted through the multi-line string");
    }

    const SHORT: &str = "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n0\n1\n<exists>\n1\n\"IntervalTier\"\n\"phones\"\n0\n1\nCOUNT\n0\n0.5\n\"a\"\n0.5\n1\nTEXT\n";

    fn short(count: &str, text: &str) -> String {
        SHORT.replace("COUNT", count).replace("TEXT", text)
    }

    #[test]
    fn reads_the_short_form() {
        let al = parse(&short("2", "\"i\""), Path::new("t.TextGrid"), None).expect("valid");
        let phones: Vec<&str> = al.segments.iter().map(|s| s.phone.as_str()).collect();
        assert_eq!(phones, ["a", "i"]);
        // A count written as a real with no fraction is read (Praat would not).
        assert!(parse(&short("2.0", "\"i\""), Path::new("t"), None).is_ok());
    }

    #[test]
    fn text_after_a_closing_quote_is_refused_with_its_line() {
        let e = parse(&short("2", "\"i\"x"), Path::new("t.TextGrid"), None)
            .expect_err("undoubled quote")
            .to_string();
        assert!(e.contains("t.TextGrid:18"), "{e}");
        assert!(e.contains("`x` right after the closing quote"), "{e}");
        // A label with a doubled quote is fine, and so is a comment after a space.
        let al = parse(
            &short("2", "\"say \"\"i\"\"\" ! note"),
            Path::new("t"),
            None,
        )
        .expect("doubled quote");
        assert_eq!(al.segments[1].phone, "say \"i\"");
    }

    #[test]
    fn a_count_that_is_not_a_number_is_refused_with_its_line() {
        for bad in ["2x", "-", "1.2.3", "+inf"] {
            let e = parse(&short(bad, "\"i\""), Path::new("t.TextGrid"), None)
                .expect_err(bad)
                .to_string();
            assert!(e.contains("t.TextGrid:12"), "{bad}: {e}");
            assert!(
                e.contains(&format!("`{bad}` is not a number")),
                "{bad}: {e}"
            );
        }
        let e = parse(&short("2.5", "\"i\""), Path::new("t"), None).expect_err("fraction");
        assert!(e.to_string().contains("is not a count"), "{e}");
    }
}
