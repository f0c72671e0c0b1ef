//! Reader and writer of HTK ASCII master macro files (MMF, `hmmdefs`) for continuous-density,
//! diagonal-covariance, single-stream HMMs.
//!
//! *Over 800 lines on purpose: one format, its reader and its writer (which round-trip each other),
//! and their tests (the last 100 lines).*
//!
//! Read: the global options `~o` (`<STREAMINFO>`, `<VECSIZE>`, `<DIAGC>`, `<NULLD>`,
//! `<HMMSETID>`, the parameter kind such as `<MFCC_E_N_D_Z>`), the macros `~v` (variance), `~m`
//! (Gaussian), `~t` (transition matrix), `~s` (state), `~h` (HMM), and inside them
//! `<BEGINHMM> <NUMSTATES> <STATE> <NUMMIXES> <MIXTURE> <MEAN> <VARIANCE> <GCONST> <TRANSP>
//! <ENDHMM>` (also `<RCLASS>`, `<SID>` and a single `<STREAM> 1`, which are skipped). Tags are
//! case-insensitive and need no space between them (HTK writes `<VECSIZE> 25<NULLD><MFCC_E_N_D_Z>`).
//! Anything else — several streams, full or inverse covariances, tied mixtures, duration models,
//! mean / transform / regression macros — is refused with an error naming the line.
//!
//! An MMF says nothing about the analysis except the parameter kind and the vector size: the
//! model's [`AnalysisConditions`](super::model::AnalysisConditions) are
//! [`AnalysisConditions::default`](super::model::AnalysisConditions::default) (Julius's
//! defaults: 16 kHz, 400-sample window, 160-sample shift, 24 channels, lifter 22, …) with the
//! kind, the vector size and, for MFCC, the number of cepstra that those two imply.
//!
//! Mixture weights and transition probabilities are stored as probabilities (converted to natural
//! logs, `0` → `-inf`); `<GCONST>` is HTK's `D ln 2π + Σ ln var` (computed when absent). States
//! get indices in the order they are defined (a `~s` macro where it is defined, an inline state
//! where it appears); a `~s` state used by several HMMs is one state.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

use super::binhmm::{MAX_BASE, MAX_HMM_STATES, MAX_VEC_SIZE, check_model, conditions_for};
use super::model::{AcousticModel, Gaussian, Hmm, ParamKind, State, Transitions};
use crate::{Error, Result};

/// Reads an HTK ASCII MMF.
pub fn load(path: &Path) -> Result<AcousticModel> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let text = String::from_utf8(bytes).map_err(|e| Error::Model {
        path: path.to_path_buf(),
        message: format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
    })?;
    read_mmf(&text, path)
}

/// Parses the text of an HTK ASCII MMF; `path` only names the file in errors.
pub fn read_mmf(text: &str, path: &Path) -> Result<AcousticModel> {
    Parser::new(text).parse().map_err(|message| Error::Model {
        path: path.to_path_buf(),
        message,
    })
}

type Res<T> = std::result::Result<T, String>;

/// The largest probability accepted (rounding slack; [`check_model`] allows log values up to
/// 1e-3, which this covers, so that what [`write_mmf`] writes reads back).
const PROB_MAX: f64 = 1.002;

const BASE_NAMES: [&str; 12] = [
    "WAVEFORM",
    "LPC",
    "LPREFC",
    "LPCEPSTRA",
    "LPDELCEP",
    "IREFC",
    "MFCC",
    "FBANK",
    "MELSPEC",
    "USER",
    "DISCRETE",
    "PLP",
];

/// HTK's name of a parameter kind (`MFCC_E_N_D_Z`).
pub fn kind_name(kind: ParamKind) -> String {
    let mut s = BASE_NAMES
        .get(usize::from(kind.base))
        .map_or_else(|| format!("BASE{}", kind.base), |b| (*b).to_string());
    for (on, q) in [
        (kind.energy, "_E"),
        (kind.no_abs_energy, "_N"),
        (kind.delta, "_D"),
        (kind.accel, "_A"),
        (kind.cmn, "_Z"),
        (kind.c0, "_0"),
    ] {
        if on {
            s.push_str(q);
        }
    }
    s
}

/// Parses HTK's name of a parameter kind; `None` when it is not one. Compression, checksums and
/// qualifiers this crate does not model (`_C _K _V _T`) are refused with a message.
pub(crate) fn kind_from_name(name: &str) -> Option<Res<ParamKind>> {
    let mut parts = name.split('_');
    let base = parts.next()?;
    let base = BASE_NAMES
        .iter()
        .position(|b| b.eq_ignore_ascii_case(base))? as u16;
    debug_assert!(base <= MAX_BASE);
    let mut k = ParamKind {
        base,
        ..ParamKind::default()
    };
    for q in parts {
        let flag = match q.to_ascii_uppercase().as_str() {
            "E" => &mut k.energy,
            "N" => &mut k.no_abs_energy,
            "D" => &mut k.delta,
            "A" => &mut k.accel,
            "Z" => &mut k.cmn,
            "0" => &mut k.c0,
            "C" | "K" | "V" | "T" => {
                return Some(Err(format!(
                    "parameter kind {name}: qualifier _{q} is not supported"
                )));
            }
            _ => return None,
        };
        if *flag {
            return Some(Err(format!(
                "parameter kind {name}: qualifier _{q} given twice"
            )));
        }
        *flag = true;
    }
    Some(Ok(k))
}

#[derive(Debug, Clone, PartialEq)]
enum Tok<'a> {
    /// `<NAME>`, upper-cased.
    Tag(String),
    /// `~x`.
    Macro(char),
    /// A quoted string, quotes removed.
    Quoted(&'a str),
    /// Anything else.
    Word(&'a str),
}

impl Tok<'_> {
    fn show(&self) -> String {
        match self {
            Tok::Tag(t) => format!("<{t}>"),
            Tok::Macro(c) => format!("~{c}"),
            Tok::Quoted(s) => format!("\"{s}\""),
            Tok::Word(w) => format!("`{w}`"),
        }
    }
}

struct Lexer<'a> {
    text: &'a str,
    pos: usize,
    line: usize,
}

impl<'a> Lexer<'a> {
    /// The next token and its line, `None` at the end.
    fn next(&mut self) -> Res<Option<(Tok<'a>, usize)>> {
        let b = self.text.as_bytes();
        while self.pos < b.len() && b[self.pos].is_ascii_whitespace() {
            if b[self.pos] == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
        if self.pos >= b.len() {
            return Ok(None);
        }
        let line = self.line;
        let start = self.pos;
        let tok = match b[start] {
            b'<' => {
                let Some(end) = self.text[start..].find('>') else {
                    return Err(format!("line {line}: unterminated tag"));
                };
                let inner = &self.text[start + 1..start + end];
                if inner.is_empty() || inner.contains(|c: char| c.is_whitespace()) {
                    return Err(format!("line {line}: malformed tag `<{inner}>`"));
                }
                self.pos = start + end + 1;
                Tok::Tag(inner.to_ascii_uppercase())
            }
            b'~' => {
                let Some(c) = self.text[start + 1..].chars().next() else {
                    return Err(format!("line {line}: lone `~` at the end of the file"));
                };
                if !c.is_ascii_alphabetic() {
                    return Err(format!("line {line}: malformed macro `~{c}`"));
                }
                self.pos = start + 2;
                Tok::Macro(c.to_ascii_lowercase())
            }
            b'"' => {
                let Some(end) = self.text[start + 1..].find(['"', '\n']) else {
                    return Err(format!("line {line}: unterminated quoted name"));
                };
                if b[start + 1 + end] != b'"' {
                    return Err(format!("line {line}: unterminated quoted name"));
                }
                self.pos = start + end + 2;
                Tok::Quoted(&self.text[start + 1..start + 1 + end])
            }
            _ => {
                let mut end = start;
                while end < b.len() && !b[end].is_ascii_whitespace() && b[end] != b'<' {
                    end += 1;
                }
                self.pos = end;
                Tok::Word(&self.text[start..end])
            }
        };
        Ok(Some((tok, line)))
    }
}

struct Parser<'a> {
    lex: Lexer<'a>,
    /// The current token (`None` at the end) and its line.
    cur: Option<Tok<'a>>,
    line: usize,
    vec_size: Option<usize>,
    kind: Option<ParamKind>,
    vars: HashMap<String, Vec<f64>>,
    gauss: HashMap<String, Gaussian>,
    trans: HashMap<String, Transitions>,
    state_macros: HashMap<String, usize>,
    states: Vec<State>,
    hmms: Vec<Hmm>,
    hmm_names: HashMap<String, usize>,
}

impl<'a> Parser<'a> {
    fn new(text: &'a str) -> Self {
        Self {
            lex: Lexer {
                text: text.strip_prefix('\u{feff}').unwrap_or(text),
                pos: 0,
                line: 1,
            },
            cur: None,
            line: 1,
            vec_size: None,
            kind: None,
            vars: HashMap::new(),
            gauss: HashMap::new(),
            trans: HashMap::new(),
            state_macros: HashMap::new(),
            states: Vec::new(),
            hmms: Vec::new(),
            hmm_names: HashMap::new(),
        }
    }

    fn advance(&mut self) -> Res<()> {
        match self.lex.next()? {
            Some((t, line)) => {
                self.cur = Some(t);
                self.line = line;
            }
            None => {
                self.cur = None;
                self.line = self.lex.line;
            }
        }
        Ok(())
    }

    fn err<T>(&self, msg: impl std::fmt::Display) -> Res<T> {
        match &self.cur {
            Some(t) => Err(format!("line {}: {msg} (found {})", self.line, t.show())),
            None => Err(format!(
                "line {}: {msg} (found the end of the file)",
                self.line
            )),
        }
    }

    fn is_tag(&self, name: &str) -> bool {
        matches!(&self.cur, Some(Tok::Tag(t)) if t == name)
    }

    fn expect_tag(&mut self, name: &str) -> Res<()> {
        if !self.is_tag(name) {
            return self.err(format!("expected <{name}>"));
        }
        self.advance()
    }

    fn number<T: std::str::FromStr>(&mut self, what: &str) -> Res<T> {
        let v = match &self.cur {
            Some(Tok::Word(w)) => w.parse::<T>().ok(),
            _ => None,
        };
        match v {
            Some(v) => {
                self.advance()?;
                Ok(v)
            }
            None => self.err(format!("expected {what}")),
        }
    }

    /// A count in `1..=max`.
    fn count(&mut self, what: &str, max: usize) -> Res<usize> {
        let line = self.line;
        let n: usize = self.number(what)?;
        if n == 0 || n > max {
            return Err(format!(
                "line {line}: {what} {n} is out of range (1 to {max})"
            ));
        }
        Ok(n)
    }

    fn float(&mut self, what: &str) -> Res<f64> {
        let line = self.line;
        let v: f64 = self.number(what)?;
        if !v.is_finite() {
            return Err(format!("line {line}: {what} is not finite"));
        }
        Ok(v)
    }

    fn floats(&mut self, n: usize, what: &str) -> Res<Vec<f64>> {
        (0..n).map(|_| self.float(what)).collect()
    }

    /// A macro name (quoted or bare).
    fn macro_name(&mut self) -> Res<String> {
        let name = match &self.cur {
            Some(Tok::Quoted(s)) | Some(Tok::Word(s)) if !s.is_empty() => s.to_string(),
            _ => return self.err("expected a macro name"),
        };
        self.advance()?;
        Ok(name)
    }

    fn dim(&self) -> Res<usize> {
        self.vec_size.ok_or_else(|| {
            format!(
                "line {}: the vector size is not known yet (no ~o <VECSIZE>)",
                self.line
            )
        })
    }

    /// A vector `<TAG> n v1 … vn` of the model's vector size.
    fn vector(&mut self, tag: &str) -> Res<Vec<f64>> {
        self.expect_tag(tag)?;
        let line = self.line;
        let n = self.count(&format!("<{tag}> size"), MAX_VEC_SIZE)?;
        let dim = self.dim()?;
        if n != dim {
            return Err(format!(
                "line {line}: <{tag}> has {n} elements, the vector size is {dim}"
            ));
        }
        self.floats(n, &format!("a <{tag}> element"))
    }

    fn variance(&mut self) -> Res<Vec<f64>> {
        let line = self.line;
        let v = self.vector("VARIANCE")?;
        if let Some(k) = v
            .iter()
            .position(|x| x.is_nan() || *x <= 0.0 || !(1.0 / x).is_finite())
        {
            return Err(format!(
                "line {line}: variance element {k} ({}) is not positive",
                v[k]
            ));
        }
        Ok(v)
    }

    fn parse(mut self) -> Res<AcousticModel> {
        self.advance()?;
        while let Some(tok) = self.cur.clone() {
            let Tok::Macro(m) = tok else {
                return self.err("expected a macro (~o, ~h, ~s, ~t, ~m, ~v)");
            };
            let line = self.line;
            self.advance()?;
            match m {
                'o' => self.global_options(true)?,
                'v' => {
                    let name = self.macro_name()?;
                    let v = self.variance()?;
                    if self.vars.insert(name.clone(), v).is_some() {
                        return Err(format!("line {line}: ~v \"{name}\" is defined twice"));
                    }
                }
                'm' => {
                    let name = self.macro_name()?;
                    let g = self.gaussian_body()?;
                    if self.gauss.insert(name.clone(), g).is_some() {
                        return Err(format!("line {line}: ~m \"{name}\" is defined twice"));
                    }
                }
                't' => {
                    let name = self.macro_name()?;
                    let t = self.transp_body(Some(name.clone()))?;
                    if self.trans.insert(name.clone(), t).is_some() {
                        return Err(format!("line {line}: ~t \"{name}\" is defined twice"));
                    }
                }
                's' => {
                    let name = self.macro_name()?;
                    if self.state_macros.contains_key(&name) {
                        return Err(format!("line {line}: ~s \"{name}\" is defined twice"));
                    }
                    let st = self.state_body(Some(name.clone()))?;
                    self.states.push(st);
                    self.state_macros.insert(name, self.states.len() - 1);
                }
                'h' => {
                    let name = self.macro_name()?;
                    if self.hmm_names.contains_key(&name) {
                        return Err(format!("line {line}: ~h \"{name}\" is defined twice"));
                    }
                    let h = self.hmm_body(name.clone())?;
                    self.hmm_names.insert(name, self.hmms.len());
                    self.hmms.push(h);
                }
                'u' | 'i' | 'x' | 'w' | 'd' | 'c' | 'r' | 'b' | 'a' | 'j' | 'p' | 'n' => {
                    return Err(format!("line {line}: macro ~{m} is not supported"));
                }
                _ => return Err(format!("line {line}: unknown macro ~{m}")),
            }
        }
        let dim = self.vec_size.ok_or("no ~o global options with <VECSIZE>")?;
        let kind = self.kind.ok_or("no parameter kind in the global options")?;
        if self.hmms.is_empty() {
            return Err("no ~h HMM definition".into());
        }
        let conditions = conditions_for(kind, dim)?;
        let model = AcousticModel {
            conditions,
            hmms: self.hmms,
            states: self.states,
        };
        check_model(&model)?;
        Ok(model)
    }

    /// Global options, at the top level (`~o`) or at the start of an HMM (`top == false`), where
    /// they must agree with the top level's.
    fn global_options(&mut self, top: bool) -> Res<()> {
        let mut streams: Option<(usize, usize)> = None;
        while let Some(Tok::Tag(t)) = self.cur.clone() {
            let line = self.line;
            match t.as_str() {
                "STREAMINFO" => {
                    self.advance()?;
                    let n = self.count("stream count", 64)?;
                    if n != 1 {
                        return Err(format!(
                            "line {line}: {n} streams: only single-stream models are supported"
                        ));
                    }
                    let v = self.count("stream size", MAX_VEC_SIZE)?;
                    streams = Some((n, v));
                }
                "VECSIZE" => {
                    self.advance()?;
                    let v = self.count("vector size", MAX_VEC_SIZE)?;
                    match self.vec_size {
                        Some(old) if old != v => {
                            return Err(format!(
                                "line {line}: vector size {v} differs from the earlier {old}"
                            ));
                        }
                        _ => self.vec_size = Some(v),
                    }
                }
                "HMMSETID" => {
                    self.advance()?;
                    if self.cur.is_none() {
                        return self.err("expected an HMM set identifier");
                    }
                    self.advance()?;
                }
                "DIAGC" | "NULLD" => self.advance()?,
                "INVDIAGC" | "FULLC" | "LLTC" | "XFORMC" => {
                    return Err(format!(
                        "line {line}: covariance kind <{t}> is not supported (only <DIAGC>)"
                    ));
                }
                "POISSOND" | "GAMMAD" | "GEND" => {
                    return Err(format!(
                        "line {line}: duration model <{t}> is not supported (only <NULLD>)"
                    ));
                }
                "MSDINFO" => {
                    return Err(format!(
                        "line {line}: multi-space distributions are not supported"
                    ));
                }
                other => match kind_from_name(other) {
                    Some(k) => {
                        let k = k.map_err(|e| format!("line {line}: {e}"))?;
                        match self.kind {
                            Some(old) if old != k => {
                                return Err(format!(
                                    "line {line}: parameter kind {} differs from the earlier {}",
                                    kind_name(k),
                                    kind_name(old)
                                ));
                            }
                            _ => self.kind = Some(k),
                        }
                        self.advance()?;
                    }
                    None if top => {
                        return Err(format!("line {line}: unknown global option <{other}>"));
                    }
                    None => break,
                },
            }
        }
        if let (Some((_, v)), Some(dim)) = (streams, self.vec_size) {
            if v != dim {
                return Err(format!(
                    "line {}: stream size {v} differs from the vector size {dim}",
                    self.line
                ));
            }
        } else if let Some((_, v)) = streams {
            self.vec_size = Some(v);
        }
        Ok(())
    }

    /// `[<RCLASS> n] <MEAN> … (<VARIANCE> … | ~v name) [<GCONST> g]` or `~m name`.
    fn gaussian(&mut self) -> Res<Gaussian> {
        if self.cur == Some(Tok::Macro('m')) {
            self.advance()?;
            let line = self.line;
            let name = self.macro_name()?;
            return self
                .gauss
                .get(&name)
                .cloned()
                .ok_or_else(|| format!("line {line}: ~m \"{name}\" is not defined"));
        }
        self.gaussian_body()
    }

    fn gaussian_body(&mut self) -> Res<Gaussian> {
        if self.is_tag("RCLASS") {
            self.advance()?;
            self.number::<i64>("a regression class")?;
        }
        if self.cur == Some(Tok::Macro('u')) {
            return self.err("mean macros (~u) are not supported");
        }
        let mean = self.vector("MEAN")?;
        let var = if self.cur == Some(Tok::Macro('v')) {
            self.advance()?;
            let line = self.line;
            let name = self.macro_name()?;
            self.vars
                .get(&name)
                .cloned()
                .ok_or_else(|| format!("line {line}: ~v \"{name}\" is not defined"))?
        } else if self.is_tag("INVCOVAR") || self.is_tag("LLTCOVAR") || self.is_tag("XFORM") {
            return self.err("only diagonal <VARIANCE> is supported");
        } else {
            self.variance()?
        };
        let gconst = if self.is_tag("GCONST") {
            self.advance()?;
            self.float("a <GCONST> value")?
        } else {
            var.len() as f64 * (2.0 * std::f64::consts::PI).ln()
                + var.iter().map(|v| v.ln()).sum::<f64>()
        };
        Ok(Gaussian {
            mean: mean.iter().map(|&m| m as f32).collect(),
            inv_var: var.iter().map(|&v| (1.0 / v) as f32).collect(),
            gconst: (-0.5 * gconst) as f32,
        })
    }

    /// A state body: `[<NUMMIXES> m] (<MIXTURE> k w gaussian)+` or one Gaussian.
    fn state_body(&mut self, name: Option<String>) -> Res<State> {
        let start = self.line;
        if self.is_tag("SID") {
            self.advance()?;
            self.number::<i64>("a state id")?;
        }
        if self.is_tag("STREAM") {
            self.advance()?;
            let line = self.line;
            let s: usize = self.number("a stream number")?;
            if s != 1 {
                return Err(format!("line {line}: stream {s}: the model has one stream"));
            }
        }
        for bad in ["SWEIGHTS", "TMIX", "DPROB", "DURATION"] {
            if self.is_tag(bad) {
                return self.err(format!("<{bad}> is not supported"));
            }
        }
        let nmix = if self.is_tag("NUMMIXES") {
            self.advance()?;
            Some(self.count("mixture count", i16::MAX as usize)?)
        } else {
            None
        };
        for bad in ["TMIX", "SWEIGHTS"] {
            if self.is_tag(bad) {
                return self.err(format!("<{bad}> is not supported"));
            }
        }
        let mut log_weights = Vec::new();
        let mut mixtures = Vec::new();
        if self.is_tag("MIXTURE") {
            let n = nmix.unwrap_or(1);
            let mut seen = vec![false; n];
            while self.is_tag("MIXTURE") {
                self.advance()?;
                let line = self.line;
                let k: usize = self.number("a mixture number")?;
                if k == 0 || k > n {
                    return Err(format!(
                        "line {line}: mixture {k} is out of range (1 to {n})"
                    ));
                }
                if std::mem::replace(&mut seen[k - 1], true) {
                    return Err(format!("line {line}: mixture {k} is given twice"));
                }
                let w = self.float("a mixture weight")?;
                if !(0.0..=PROB_MAX).contains(&w) {
                    return Err(format!(
                        "line {line}: mixture weight {w} is not a probability"
                    ));
                }
                let g = self.gaussian()?;
                log_weights.push(if w == 0.0 {
                    f32::NEG_INFINITY
                } else {
                    w.ln() as f32
                });
                mixtures.push(g);
            }
        } else {
            if matches!(nmix, Some(n) if n != 1) {
                return self.err("expected <MIXTURE>");
            }
            mixtures.push(self.gaussian()?);
            log_weights.push(0.0);
        }
        if mixtures.is_empty() {
            return Err(format!("line {start}: state without a mixture"));
        }
        Ok(State {
            name,
            log_weights,
            mixtures: mixtures.into(),
        })
    }

    /// `<TRANSP> n` and `n × n` probabilities.
    fn transp_body(&mut self, name: Option<String>) -> Res<Transitions> {
        self.expect_tag("TRANSP")?;
        let line = self.line;
        let n = self.count("<TRANSP> size", MAX_HMM_STATES)?;
        if n < 3 {
            return Err(format!("line {line}: <TRANSP> size {n} is below 3"));
        }
        let mut log_a = Vec::with_capacity(n * n);
        for _ in 0..n * n {
            let l = self.line;
            let p = self.float("a transition probability")?;
            if !(0.0..=PROB_MAX).contains(&p) {
                return Err(format!(
                    "line {l}: transition probability {p} is not in [0, 1]"
                ));
            }
            log_a.push(if p == 0.0 {
                f32::NEG_INFINITY
            } else {
                p.ln() as f32
            });
        }
        Ok(Transitions { name, n, log_a })
    }

    fn hmm_body(&mut self, name: String) -> Res<Hmm> {
        let start = self.line;
        self.expect_tag("BEGINHMM")?;
        self.global_options(false)?;
        self.expect_tag("NUMSTATES")?;
        let line = self.line;
        let n = self.count("<NUMSTATES>", MAX_HMM_STATES)?;
        if n < 3 {
            return Err(format!("line {line}: <NUMSTATES> {n} is below 3"));
        }
        let mut ids: Vec<Option<usize>> = vec![None; n - 2];
        while self.is_tag("STATE") {
            self.advance()?;
            let line = self.line;
            let k: usize = self.number("a state number")?;
            if k < 2 || k > n - 1 {
                return Err(format!(
                    "line {line}: state {k} is out of range (2 to {} in a {n}-state HMM)",
                    n - 1
                ));
            }
            if ids[k - 2].is_some() {
                return Err(format!("line {line}: state {k} is given twice"));
            }
            let idx = if self.cur == Some(Tok::Macro('s')) {
                self.advance()?;
                let l = self.line;
                let sname = self.macro_name()?;
                *self
                    .state_macros
                    .get(&sname)
                    .ok_or_else(|| format!("line {l}: ~s \"{sname}\" is not defined"))?
            } else {
                let st = self.state_body(None)?;
                self.states.push(st);
                self.states.len() - 1
            };
            ids[k - 2] = Some(idx);
        }
        let mut states = Vec::with_capacity(n - 2);
        for (k, id) in ids.into_iter().enumerate() {
            match id {
                Some(i) => states.push(i),
                None => {
                    return Err(format!(
                        "line {start}: HMM \"{name}\" has no <STATE> {}",
                        k + 2
                    ));
                }
            }
        }
        let trans = if self.cur == Some(Tok::Macro('t')) {
            self.advance()?;
            let l = self.line;
            let tname = self.macro_name()?;
            self.trans
                .get(&tname)
                .cloned()
                .ok_or_else(|| format!("line {l}: ~t \"{tname}\" is not defined"))?
        } else {
            if !self.is_tag("TRANSP") {
                return self.err("expected <STATE>, <TRANSP> or ~t");
            }
            self.transp_body(None)?
        };
        if trans.n != n {
            return Err(format!(
                "line {}: HMM \"{name}\" has {n} states but a {}×{} transition matrix",
                self.line, trans.n, trans.n
            ));
        }
        if self.is_tag("DURATION") {
            return self.err("duration models are not supported");
        }
        self.expect_tag("ENDHMM")?;
        Ok(Hmm {
            name,
            states,
            trans,
        })
    }
}

/// Writes a model as an HTK ASCII MMF that [`read_mmf`] (and HTK) read back: `~o` with the kind
/// and vector size, named transition matrices as `~t` macros, states as `~s` macros where they are
/// named or shared, inline otherwise, then every HMM. Floats are written with the shortest
/// representation that reads back to the same value; variances are `1 / inv_var`, `<GCONST>`
/// is `−2 gconst`, weights and transitions are probabilities.
///
/// The states read back get the same indices when the macro states (named or shared) come first
/// in the model's state order and the others follow in the order the HMMs use them (as in a
/// model read from an MMF, and in the bundled model). Otherwise every state is written as a `~s`
/// macro, unnamed ones under a generated name `state<index>` (with `_` appended while that is
/// taken), so that the order survives.
pub fn write_mmf(model: &AcousticModel) -> String {
    let c = &model.conditions;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "~o\n<STREAMINFO> 1 {v}\n<VECSIZE> {v}<NULLD><{k}><DIAGC>",
        v = c.vec_size,
        k = kind_name(c.kind)
    );

    // Which states are written inline.
    let mut uses = vec![0usize; model.states.len()];
    for h in &model.hmms {
        for &s in &h.states {
            if let Some(u) = uses.get_mut(s) {
                *u += 1;
            }
        }
    }
    let candidate: Vec<bool> = model
        .states
        .iter()
        .zip(&uses)
        .map(|(s, &u)| s.name.is_none() && u == 1)
        .collect();
    let n_macro = candidate.iter().take_while(|c| !**c).count();
    let order_kept = candidate[n_macro..].iter().all(|c| *c) && {
        let mut next = n_macro;
        model.hmms.iter().flat_map(|h| &h.states).all(|&s| {
            if s < n_macro {
                true
            } else if s == next {
                next += 1;
                true
            } else {
                false
            }
        })
    };
    let inline: Vec<bool> = if order_kept {
        candidate
    } else {
        vec![false; model.states.len()]
    };
    let taken: std::collections::HashSet<&str> = model
        .states
        .iter()
        .filter_map(|s| s.name.as_deref())
        .collect();
    let state_name = |i: usize| -> String {
        model.states[i].name.clone().unwrap_or_else(|| {
            let mut n = format!("state{i}");
            while taken.contains(n.as_str()) {
                n.push('_');
            }
            n
        })
    };

    let mut written_t = std::collections::HashSet::new();
    for h in &model.hmms {
        if let Some(n) = &h.trans.name
            && written_t.insert(n.as_str())
        {
            let _ = writeln!(out, "~t {}", quote(n));
            write_transp(&mut out, &h.trans);
        }
    }
    for (i, st) in model.states.iter().enumerate() {
        if !inline[i] {
            let _ = writeln!(out, "~s {}", quote(&state_name(i)));
            write_state(&mut out, st);
        }
    }
    for h in &model.hmms {
        let _ = writeln!(out, "~h {}", quote(&h.name));
        let _ = writeln!(out, "<BEGINHMM>\n<NUMSTATES> {}", h.states.len() + 2);
        for (k, &s) in h.states.iter().enumerate() {
            let _ = writeln!(out, "<STATE> {}", k + 2);
            if inline.get(s).copied().unwrap_or(false) {
                write_state(&mut out, &model.states[s]);
            } else {
                let _ = writeln!(out, "~s {}", quote(&state_name(s)));
            }
        }
        match &h.trans.name {
            Some(n) => {
                let _ = writeln!(out, "~t {}", quote(n));
            }
            None => write_transp(&mut out, &h.trans),
        }
        out.push_str("<ENDHMM>\n");
    }
    out
}

fn quote(name: &str) -> String {
    format!("\"{name}\"")
}

fn prob(log: f32) -> f64 {
    f64::from(log).exp()
}

fn write_floats(out: &mut String, vals: impl Iterator<Item = f64>) {
    for v in vals {
        let _ = write!(out, " {v:e}");
    }
    out.push('\n');
}

fn write_state(out: &mut String, st: &State) {
    let _ = writeln!(out, "<NUMMIXES> {}", st.mixtures.len());
    for (k, (g, w)) in st.mixtures.iter().zip(&st.log_weights).enumerate() {
        let _ = writeln!(out, "<MIXTURE> {} {:e}", k + 1, prob(*w));
        let _ = writeln!(out, "<MEAN> {}", g.mean.len());
        write_floats(out, g.mean.iter().map(|&m| f64::from(m)));
        let _ = writeln!(out, "<VARIANCE> {}", g.inv_var.len());
        write_floats(out, g.inv_var.iter().map(|&iv| 1.0 / f64::from(iv)));
        let _ = writeln!(out, "<GCONST> {:e}", -2.0 * f64::from(g.gconst));
    }
}

fn write_transp(out: &mut String, t: &Transitions) {
    let _ = writeln!(out, "<TRANSP> {}", t.n);
    for row in t.log_a.chunks(t.n.max(1)) {
        write_floats(out, row.iter().map(|&l| prob(l)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = "~o\n<STREAMINFO> 1 2\n<VECSIZE> 2<NULLD><MFCC_D><DIAGC>\n\
~v \"var0\"\n<VARIANCE> 2\n 1.0 4.0\n\
~s \"shared\"\n<MEAN> 2\n 0 0\n~v \"var0\"\n\
~t \"T3\"\n<TRANSP> 3\n 0 1 0\n 0 0.5 0.5\n 0 0 0\n\
~h \"a\"\n<BEGINHMM>\n<NUMSTATES> 4\n<STATE> 2\n~s \"shared\"\n<STATE> 3\n<NUMMIXES> 2\n\
<MIXTURE> 1 0.25\n<MEAN> 2\n 1 1\n<VARIANCE> 2\n 1 1\n<GCONST> 1.8378771e+00\n\
<MIXTURE> 2 0.75\n<MEAN> 2\n -1 -1\n<VARIANCE> 2\n 1 1\n\
<TRANSP> 4\n 0 1 0 0\n 0 0.5 0.5 0\n 0 0 0.5 0.5\n 0 0 0 0\n<ENDHMM>\n\
~h \"b\"\n<BEGINHMM>\n<NUMSTATES> 3\n<STATE> 2\n~s \"shared\"\n~t \"T3\"\n<ENDHMM>\n";

    #[test]
    fn tiny_model() {
        let m = read_mmf(TINY, Path::new("t.mmf")).unwrap();
        assert_eq!(m.conditions.vec_size, 2);
        assert!(m.conditions.kind.delta && !m.conditions.kind.energy);
        assert_eq!(m.conditions.cepstra, 1);
        assert_eq!(m.states.len(), 2);
        assert_eq!(m.hmms[0].states, vec![0, 1]);
        assert_eq!(m.hmms[1].states, vec![0]);
        assert_eq!(m.hmms[1].trans.name.as_deref(), Some("T3"));
        let g = &m.states[0].mixtures[0];
        assert_eq!(g.inv_var, vec![1.0, 0.25]);
        // gconst computed: -0.5 (2 ln 2π + ln 4)
        let want = -0.5 * (2.0 * (2.0 * std::f64::consts::PI).ln() + 4f64.ln());
        assert!((f64::from(g.gconst) - want).abs() < 1e-6);
        assert!((m.states[1].log_weights[0] - 0.25f32.ln()).abs() < 1e-7);
        assert_eq!(m.hmms[0].trans.get(0, 2), f32::NEG_INFINITY);
        let again = read_mmf(&write_mmf(&m), Path::new("w.mmf")).unwrap();
        assert_eq!(again.states.len(), 2);
        assert_eq!(again.hmms, m.hmms);
        assert_eq!(again.states[0].name.as_deref(), Some("shared"));
        assert_eq!(again.states[1].name, None);
    }

    #[test]
    fn errors_name_the_line() {
        let bad = TINY.replace("<MEAN> 2\n 1 1", "<MEAN> 3\n 1 1 1");
        let e = read_mmf(&bad, Path::new("t.mmf")).unwrap_err().to_string();
        assert!(e.starts_with("t.mmf: line 24:"), "{e}");
        assert!(e.contains("3 elements"), "{e}");
        let bad = TINY.replace(" 0 0.5 0.5 0\n", " 0 0.5 0.7 0\n");
        let e = read_mmf(&bad, Path::new("t.mmf")).unwrap_err().to_string();
        assert!(e.contains("sums to 1.2"), "{e}");
        let bad = TINY.replace("~s \"shared\"\n~t", "~s \"missing\"\n~t");
        let e = read_mmf(&bad, Path::new("t.mmf")).unwrap_err().to_string();
        assert!(e.contains("line 44") && e.contains("not defined"), "{e}");
        let bad = TINY.replace("<DIAGC>", "<FULLC>");
        let e = read_mmf(&bad, Path::new("t.mmf")).unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("FULLC"), "{e}");
        let bad = TINY.replace(" 1.0 4.0", " 1.0 nan");
        let e = read_mmf(&bad, Path::new("t.mmf")).unwrap_err().to_string();
        assert!(e.contains("line 6") && e.contains("not finite"), "{e}");
        let cut = &TINY[..TINY.len() - 10];
        let e = read_mmf(cut, Path::new("t.mmf")).unwrap_err().to_string();
        assert!(e.contains("end of the file"), "{e}");
    }

    #[test]
    fn unsupported_and_duplicate() {
        for (from, to, needle) in [
            (
                "<NUMMIXES> 2",
                "<NUMMIXES> 2 <TMIX>",
                "<TMIX> is not supported",
            ),
            ("<STREAMINFO> 1 2", "<STREAMINFO> 2 1 1", "2 streams"),
            ("~t \"T3\"", "~s \"shared\"", "defined twice"),
            ("~h \"b\"", "~h \"a\"", "defined twice"),
            ("<MEAN> 2\n 0 0", "~u \"m\"", "~u"),
            ("<GCONST> 1.8378771e+00", "<GCONST> inf", "not finite"),
            ("<MIXTURE> 2 0.75", "<MIXTURE> 1 0.75", "given twice"),
            ("<STATE> 3", "<STATE> 4", "out of range"),
        ] {
            let bad = TINY.replacen(from, to, 1);
            assert_ne!(bad, TINY, "{from}");
            let e = read_mmf(&bad, Path::new("t")).unwrap_err().to_string();
            assert!(e.contains(needle) && e.contains("line "), "{from}: {e}");
        }
    }

    #[test]
    fn kind_names() {
        for n in ["MFCC_E_N_D_Z", "FBANK", "MFCC_0_D_A", "PLP_E_D_A_Z"] {
            let k = kind_from_name(n).unwrap().unwrap();
            let back = kind_name(k);
            assert_eq!(kind_from_name(&back).unwrap().unwrap(), k, "{n}");
        }
        assert_eq!(
            kind_name(kind_from_name("mfcc_e_n_d_z").unwrap().unwrap()),
            "MFCC_E_N_D_Z"
        );
        assert!(kind_from_name("MFCC_C").unwrap().is_err());
        assert!(kind_from_name("MFCC_Q").is_none());
        assert!(kind_from_name("BEGINHMM").is_none());
    }
}
