//! Reader of Julius's binary HMM format (`JBINHMM`, as written by Julius's `mkbinhmm`).
//!
//! *Over 800 lines on purpose: the reader follows Julius's `read_binhmm.c` table by table, in its
//! order, so the two can be compared side by side; the last 50 lines are tests.*
//!
//! The format (defined by Julius's `libsent/src/hmminfo/read_binhmm.c` and
//! `write_binhmm.c`) is big-endian throughout. It starts with a NUL-terminated header string:
//!
//! - `"JBINHMM\n"` (version 1): no embedded analysis parameters, variances stored as they are;
//! - `"JBINHMMV2"` followed by a qualifier string made of `_P` (the analysis parameters, Julius's
//!   `Value`, follow the header), `_V` (variances are stored already inverted) and `_M` (mixture
//!   pdfs are stored as a separate table that states refer to).
//!
//! Then come the HMM options (stream count, 50 stream sizes, vector size, covariance kind,
//! duration kind, HTK parameter kind), the mixture tying type, and the tables, each a `u32`
//! count followed by its records, later records referring to earlier ones by index:
//! transitions, variances, Gaussians, (tied-mixture codebooks), (mixture pdfs), states, HMMs.
//!
//! The analysis conditions come from the embedded `Value` (versions 1 to 3) when there is one;
//! otherwise (version 1 files, such as the bundled model, and V2 files without `_P`) they are
//! [`AnalysisConditions::default`] (Julius's defaults). The parameter kind and the vector size
//! always come from the options, and for MFCC the number of cepstra is derived from them.
//!
//! Conventions of the stored values, checked against Julius's readers and against the bundled
//! model:
//!
//! - transitions are **log10** probabilities (Julius converts HTK's probabilities with `log10`
//!   before writing), `-1000000` (Julius's `LOG_ZERO`) for no arc; they are converted here to
//!   natural logs with `-inf` for no arc;
//! - mixture weights are natural logs (`LOG_ZERO` becomes `-inf`);
//! - a Gaussian's stored `gconst` is HTK's `GCONST = D ln 2π + Σ ln var`; the model keeps
//!   `-½ GCONST`;
//! - an HMM lists `n` state indices including the non-emitting entry and exit, which hold an
//!   out-of-range index; its transition matrix is `n × n`.
//!
//! The HMMs are kept in the order of their definition in the original HTK MMF: Julius writes them
//! in reverse of that order (it keeps them in a list that it prepends to), so the records are
//! reversed on reading. States keep their stored order (their ids) and their sharing: an HMM
//! refers to states by index.
//!
//! Everything is validated: counts against the bytes left (nothing is allocated on a header's word
//! alone), NaN and infinities, indices, vector sizes, transition sizes and row sums. Any problem
//! is an [`Error::Model`] naming the file; nothing here panics on bad input.

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use super::model::{
    AcousticModel, AnalysisConditions, Gaussian, Hmm, ParamKind, State, Transitions,
};
use crate::{Error, Result};

/// Stored logs at or below this are taken as "no arc" / "zero weight" (Julius writes `LOG_ZERO`,
/// -1000000).
const LOG_ZERO_THRESHOLD: f32 = -100_000.0;
/// Julius's stream-size table length.
const MAX_STREAMS: usize = 50;
/// Julius's longest name string.
const MAX_NAME: usize = 1024;
/// The largest feature vector accepted.
pub(crate) const MAX_VEC_SIZE: usize = 4096;
/// The most states (entry and exit included) one HMM may have.
pub(crate) const MAX_HMM_STATES: usize = 1024;
/// How far a transition row's probabilities may sum away from 1.
pub(crate) const ROW_SUM_TOLERANCE: f64 = 0.02;

const HEADER_V1: &[u8] = b"JBINHMM\n";
const HEADER_V2: &[u8] = b"JBINHMMV2";
/// The newest version of Julius's embedded `Value` block.
const VALUE_VERSION: i16 = 3;

/// The bundled acoustic model: the Julius segmentation kit's monophones (MIT, see
/// `assets/models/License.md`).
static BUNDLED_BYTES: &[u8] =
    include_bytes!("../../../../assets/models/hmmdefs_monof_mix16_gid.binhmm");
/// The name the bundled model's errors carry.
const BUNDLED_NAME: &str = "assets/models/hmmdefs_monof_mix16_gid.binhmm (bundled)";

/// Reads a Julius binary HMM file.
pub fn load(path: &Path) -> Result<AcousticModel> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    read_binhmm(&bytes, path)
}

/// The bundled model (the segmentation kit's 43 Japanese monophones), parsed once on first use
/// and kept for the life of the process: the same `&'static` model is returned every time.
pub fn bundled() -> Result<&'static AcousticModel> {
    static MODEL: OnceLock<std::result::Result<AcousticModel, String>> = OnceLock::new();
    let parsed = MODEL.get_or_init(|| {
        read_binhmm(BUNDLED_BYTES, Path::new(BUNDLED_NAME)).map_err(|e| match e {
            Error::Model { message, .. } => message,
            other => other.to_string(),
        })
    });
    match parsed {
        Ok(model) => Ok(model),
        Err(message) => Err(Error::Model {
            path: PathBuf::from(BUNDLED_NAME),
            message: message.clone(),
        }),
    }
}

/// The bundled model's bytes, as they are in the binary.
pub fn bundled_bytes() -> &'static [u8] {
    BUNDLED_BYTES
}

/// Parses the bytes of a Julius binary HMM file; `path` only names the file in errors.
pub fn read_binhmm(bytes: &[u8], path: &Path) -> Result<AcousticModel> {
    parse(bytes).map_err(|message| Error::Model {
        path: path.to_path_buf(),
        message,
    })
}

type Res<T> = std::result::Result<T, String>;

/// A big-endian cursor that never reads past the end.
struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    fn take(&mut self, n: usize, what: &dyn Fn() -> String) -> Res<&'a [u8]> {
        if n > self.remaining() {
            return Err(format!(
                "truncated: {} needs {n} bytes at byte {}, {} left",
                what(),
                self.pos,
                self.remaining()
            ));
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn u8(&mut self, what: &dyn Fn() -> String) -> Res<u8> {
        Ok(self.take(1, what)?[0])
    }

    fn i16(&mut self, what: &dyn Fn() -> String) -> Res<i16> {
        let b = self.take(2, what)?;
        Ok(i16::from_be_bytes([b[0], b[1]]))
    }

    fn i32(&mut self, what: &dyn Fn() -> String) -> Res<i32> {
        let b = self.take(4, what)?;
        Ok(i32::from_be_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn u32(&mut self, what: &dyn Fn() -> String) -> Res<u32> {
        let b = self.take(4, what)?;
        Ok(u32::from_be_bytes([b[0], b[1], b[2], b[3]]))
    }

    /// A float that must be finite.
    fn f32(&mut self, what: &dyn Fn() -> String) -> Res<f32> {
        let b = self.take(4, what)?;
        let v = f32::from_be_bytes([b[0], b[1], b[2], b[3]]);
        if !v.is_finite() {
            return Err(format!(
                "{} is not finite ({v}) at byte {}",
                what(),
                self.pos - 4
            ));
        }
        Ok(v)
    }

    /// `n` finite floats.
    fn f32s(&mut self, n: usize, what: &dyn Fn() -> String) -> Res<Vec<f32>> {
        let start = self.pos;
        let b = self.take(n.saturating_mul(4), what)?;
        let mut out = Vec::with_capacity(n);
        for (k, c) in b.chunks_exact(4).enumerate() {
            let v = f32::from_be_bytes([c[0], c[1], c[2], c[3]]);
            if !v.is_finite() {
                return Err(format!(
                    "{}: element {k} is not finite ({v}) at byte {}",
                    what(),
                    start + 4 * k
                ));
            }
            out.push(v);
        }
        Ok(out)
    }

    /// A NUL-terminated raw string (at most [`MAX_NAME`] bytes).
    fn raw_str(&mut self, what: &dyn Fn() -> String) -> Res<&'a [u8]> {
        let rest = &self.bytes[self.pos..];
        let window = &rest[..rest.len().min(MAX_NAME + 1)];
        match window.iter().position(|&b| b == 0) {
            Some(end) => {
                self.pos += end + 1;
                Ok(&rest[..end])
            }
            None if rest.len() > MAX_NAME => Err(format!(
                "{} at byte {} is longer than {MAX_NAME} bytes (no NUL terminator)",
                what(),
                self.pos
            )),
            None => Err(format!(
                "truncated: {} at byte {} has no NUL terminator before the end of the file",
                what(),
                self.pos
            )),
        }
    }

    /// A name: `None` when empty; must be UTF-8.
    fn name(&mut self, what: &dyn Fn() -> String) -> Res<Option<String>> {
        let start = self.pos;
        let raw = self.raw_str(what)?;
        if raw.is_empty() {
            return Ok(None);
        }
        match std::str::from_utf8(raw) {
            Ok(s) => Ok(Some(s.to_string())),
            Err(_) => Err(format!("{} at byte {start} is not UTF-8", what())),
        }
    }

    /// A record count, checked against the bytes left given each record's smallest size.
    fn count(&mut self, min_record: usize, what: &str) -> Res<usize> {
        let at = self.pos;
        let n = self.u32(&|| format!("the number of {what}"))? as usize;
        if n.saturating_mul(min_record) > self.remaining() {
            return Err(format!(
                "truncated or corrupt: the file claims {n} {what} at byte {at}, more than the {} bytes left can hold",
                self.remaining()
            ));
        }
        Ok(n)
    }
}

/// A stored log10 probability → natural log, `-inf` for Julius's zero.
fn log10_to_ln(v: f32) -> f32 {
    if v <= LOG_ZERO_THRESHOLD {
        f32::NEG_INFINITY
    } else {
        (f64::from(v) * std::f64::consts::LN_10) as f32
    }
}

/// HTK parameter-kind qualifier bits.
pub(crate) mod kind_bits {
    pub const E: u16 = 0x0040;
    pub const N: u16 = 0x0080;
    pub const D: u16 = 0x0100;
    pub const A: u16 = 0x0200;
    pub const C: u16 = 0x0400;
    pub const Z: u16 = 0x0800;
    pub const ZERO: u16 = 0x2000;
    pub const BASE: u16 = 0x003f;
}

/// The highest HTK base code accepted (PLP).
pub(crate) const MAX_BASE: u16 = 11;

/// Decodes an HTK parameter-kind code. Compressed (`_C`) and the VQ / third-difference bits are
/// refused; the checksum bit (`_K`) is ignored.
pub(crate) fn kind_from_code(code: u16) -> Res<ParamKind> {
    use kind_bits::*;
    let base = code & BASE;
    if base > MAX_BASE {
        return Err(format!(
            "unknown HTK parameter base type {base} (kind 0x{code:04x})"
        ));
    }
    if code & C != 0 {
        return Err(format!(
            "compressed parameter kind (_C, 0x{code:04x}) is not supported"
        ));
    }
    if code & 0xc000 != 0 {
        return Err(format!(
            "unsupported parameter kind qualifier bits in 0x{code:04x}"
        ));
    }
    Ok(ParamKind {
        base,
        energy: code & E != 0,
        no_abs_energy: code & N != 0,
        delta: code & D != 0,
        accel: code & A != 0,
        cmn: code & Z != 0,
        c0: code & ZERO != 0,
    })
}

/// The analysis conditions of a model whose file gives only the parameter kind and vector size:
/// Julius's defaults ([`AnalysisConditions::default`]) for everything else, the number of
/// cepstra derived from the kind and the vector size for MFCC.
pub(crate) fn conditions_for(kind: ParamKind, vec_size: usize) -> Res<AnalysisConditions> {
    let mut c = AnalysisConditions {
        kind,
        vec_size,
        ..AnalysisConditions::default()
    };
    c.cepstra = base_coefficients(kind, vec_size)?;
    if kind.base != ParamKind::MFCC {
        // Not MFCC: the count of base coefficients is not a cepstrum count; keep the default.
        c.cepstra = AnalysisConditions::default().cepstra;
    }
    Ok(c)
}

/// The number of base coefficients (without energy / c0) that a kind and vector size imply:
/// `vec = (base + E + 0) · (1 + D + A) − N`.
pub(crate) fn base_coefficients(kind: ParamKind, vec_size: usize) -> Res<usize> {
    let blocks = 1 + usize::from(kind.delta) + usize::from(kind.accel);
    if kind.accel && !kind.delta {
        return Err("parameter kind has _A without _D".into());
    }
    if kind.no_abs_energy && !(kind.energy || kind.c0) {
        return Err("parameter kind has _N without _E or _0".into());
    }
    if kind.no_abs_energy && !kind.delta {
        return Err(
            "parameter kind has _N without _D (nothing would be left of the energy)".into(),
        );
    }
    let total = vec_size + usize::from(kind.no_abs_energy);
    let extra = usize::from(kind.energy) + usize::from(kind.c0);
    if !total.is_multiple_of(blocks) || total / blocks <= extra {
        return Err(format!(
            "vector size {vec_size} does not fit parameter kind {}",
            super::mmf::kind_name(kind)
        ));
    }
    Ok(total / blocks - extra)
}

/// Julius's embedded `Value` block.
fn read_value(cur: &mut Cursor, cond: &mut AnalysisConditions) -> Res<()> {
    let w = |s: &'static str| move || format!("embedded analysis parameter {s}");
    let version = cur.i16(&w("version"))?;
    if !(1..=VALUE_VERSION).contains(&version) {
        return Err(format!(
            "unsupported embedded analysis parameter version {version} (Julius reads 1 to {VALUE_VERSION})"
        ));
    }
    let mut smp_period = cur.i32(&w("smp_period"))?;
    let mut smp_freq = cur.i32(&w("smp_freq"))?;
    let mut framesize = cur.i32(&w("framesize"))?;
    let mut frameshift = cur.i32(&w("frameshift"))?;
    if smp_period == 0 && framesize == 0 && smp_freq != 0 && frameshift != 0 {
        // Written by a 64-bit build whose period and rate were 8 bytes wide.
        smp_period = smp_freq;
        smp_freq = frameshift;
        framesize = cur.i32(&w("framesize"))?;
        frameshift = cur.i32(&w("frameshift"))?;
    }
    let preemph = cur.f32(&w("preEmph"))?;
    let lifter = cur.i32(&w("lifter"))?;
    let fbank = cur.i32(&w("fbank_num"))?;
    let del_win = cur.i32(&w("delWin"))?;
    let acc_win = cur.i32(&w("accWin"))?;
    let sil_floor = cur.f32(&w("silFloor"))?;
    let escale = cur.f32(&w("escale"))?;
    let hipass = cur.i32(&w("hipass"))?;
    let lopass = cur.i32(&w("lopass"))?;
    let enormal = cur.i32(&w("enormal"))?;
    let raw_e = cur.i32(&w("raw_e"))?;
    if version == 1 {
        // Spectral-subtraction alpha and floor, dropped from version 2 on.
        cur.f32(&w("ss_alpha"))?;
        cur.f32(&w("ss_floor"))?;
    }
    let zmean = cur.i32(&w("zmeanframe"))?;
    let usepower = if version >= 3 {
        cur.i32(&w("usepower"))?
    } else {
        0
    };

    let rate = if smp_freq > 0 {
        smp_freq
    } else if smp_period > 0 {
        (1.0e7 / f64::from(smp_period)).round() as i32
    } else {
        return Err(format!(
            "embedded analysis parameters have no sampling rate (smp_freq {smp_freq}, smp_period {smp_period})"
        ));
    };
    if !(1000..=1_000_000).contains(&rate) {
        return Err(format!("embedded sampling rate {rate} Hz is out of range"));
    }
    let positive = |v: i32, name: &str, max: i32| -> Res<usize> {
        if v <= 0 || v > max {
            Err(format!("embedded {name} {v} is out of range (1 to {max})"))
        } else {
            Ok(v as usize)
        }
    };
    let nonneg = |v: i32, name: &str, max: i32| -> Res<u32> {
        if v < 0 || v > max {
            Err(format!("embedded {name} {v} is out of range (0 to {max})"))
        } else {
            Ok(v as u32)
        }
    };
    let cutoff = |v: i32, name: &str| -> Res<Option<f32>> {
        match v {
            -1 => Ok(None),
            v if (0..=rate).contains(&v) => Ok(Some(v as f32)),
            v => Err(format!("embedded {name} {v} Hz is out of range")),
        }
    };
    cond.sample_rate = rate as u32;
    cond.window = positive(framesize, "window size", 1 << 20)?;
    cond.shift = positive(frameshift, "frame shift", 1 << 20)?;
    cond.preemph = preemph;
    cond.lifter = nonneg(lifter, "lifter", 10_000)?;
    cond.fbank = positive(fbank, "filterbank channel count", 10_000)?;
    cond.delta_window = nonneg(del_win, "delta window", 1000)? as usize;
    cond.accel_window = nonneg(acc_win, "acceleration window", 1000)? as usize;
    cond.sil_floor = sil_floor;
    cond.escale = escale;
    cond.hipass = cutoff(hipass, "high cut-off (HIFREQ)")?;
    cond.lopass = cutoff(lopass, "low cut-off (LOFREQ)")?;
    cond.enormal = enormal != 0;
    cond.raw_energy = raw_e != 0;
    cond.zmean_frame = zmean != 0;
    cond.use_power = usepower != 0;
    Ok(())
}

/// One mixture pdf as stored: Gaussian indices (`None` = none) and log weights, or a codebook.
enum RawPdf {
    Mix {
        dens: Vec<Option<usize>>,
        weights: Vec<f32>,
    },
    Tied {
        codebook: usize,
        weights: Vec<f32>,
    },
}

fn read_pdf(
    cur: &mut Cursor,
    what: &dyn Fn() -> String,
    n_dens: usize,
    codebooks: &[Vec<Option<usize>>],
    tied: bool,
) -> Res<RawPdf> {
    let at = cur.pos;
    let mix = cur.i16(&|| format!("{}: mixture count", what()))?;
    if mix == -1 {
        if !tied {
            return Err(format!(
                "{} at byte {at} refers to a tied-mixture codebook, but the model is not tied-mixture",
                what()
            ));
        }
        let cb = cur.u32(&|| format!("{}: codebook index", what()))? as usize;
        let Some(book) = codebooks.get(cb) else {
            return Err(format!(
                "{}: codebook index {cb} out of range ({} codebooks)",
                what(),
                codebooks.len()
            ));
        };
        let weights = cur.f32s(book.len(), &|| format!("{}: mixture weights", what()))?;
        return Ok(RawPdf::Tied {
            codebook: cb,
            weights,
        });
    }
    if mix <= 0 {
        return Err(format!(
            "{} at byte {at}: mixture count {mix} is not positive",
            what()
        ));
    }
    let mix = mix as usize;
    let raw = cur.take(mix * 4, &|| format!("{}: Gaussian indices", what()))?;
    let dens = raw
        .chunks_exact(4)
        .map(|c| {
            let d = u32::from_be_bytes([c[0], c[1], c[2], c[3]]) as usize;
            (d < n_dens).then_some(d)
        })
        .collect();
    let weights = cur.f32s(mix, &|| format!("{}: mixture weights", what()))?;
    Ok(RawPdf::Mix { dens, weights })
}

/// Builds a state from a stored pdf, dropping components without a Gaussian (Julius skips them).
/// States of one codebook share its Gaussians (`shared`, filled on first use).
fn build_state(
    name: Option<String>,
    pdf: &RawPdf,
    gaussians: &[Gaussian],
    codebooks: &[Vec<Option<usize>>],
    shared: &mut [Option<Arc<[Gaussian]>>],
    what: &dyn Fn() -> String,
) -> Res<State> {
    let (dens, weights): (&[Option<usize>], &[f32]) = match pdf {
        RawPdf::Mix { dens, weights } => (dens, weights),
        RawPdf::Tied { codebook, weights } => (&codebooks[*codebook], weights),
    };
    let present = || dens.iter().flatten().map(|&d| gaussians[d].clone());
    let mixtures: Arc<[Gaussian]> = match pdf {
        RawPdf::Mix { .. } => present().collect(),
        RawPdf::Tied { codebook, .. } => shared[*codebook]
            .get_or_insert_with(|| present().collect())
            .clone(),
    };
    let mut log_weights = Vec::with_capacity(dens.len());
    for (k, (d, &w)) in dens.iter().zip(weights).enumerate() {
        if d.is_none() {
            continue;
        }
        if w > 1e-3 {
            return Err(format!(
                "{}: mixture {k} has log weight {w} > 0 (weight above 1)",
                what()
            ));
        }
        log_weights.push(if w <= LOG_ZERO_THRESHOLD {
            f32::NEG_INFINITY
        } else {
            w
        });
    }
    if mixtures.is_empty() {
        return Err(format!("{} has no Gaussian", what()));
    }
    Ok(State {
        name,
        log_weights,
        mixtures,
    })
}

fn parse(bytes: &[u8]) -> Res<AcousticModel> {
    if bytes.starts_with(&[0x1f, 0x8b]) {
        return Err("gzip-compressed: decompress it first (gunzip)".into());
    }
    let mut cur = Cursor { bytes, pos: 0 };

    // Header.
    let magic = cur
        .raw_str(&|| "the header".to_string())
        .map_err(|_| not_binhmm(bytes))?;
    let (embedded, inverted, mpdf_macro) = if magic == HEADER_V1 {
        (false, false, false)
    } else if magic == HEADER_V2 {
        let q = cur.raw_str(&|| "the header qualifiers".to_string())?;
        let (mut p, mut v, mut m) = (false, false, false);
        let mut it = q.iter();
        while let Some(&c) = it.next() {
            if c != b'_' {
                return Err(format!(
                    "malformed header qualifiers `{}`",
                    String::from_utf8_lossy(q)
                ));
            }
            match it.next() {
                Some(b'P') => p = true,
                Some(b'V') => v = true,
                Some(b'M') => m = true,
                Some(&o) => {
                    return Err(format!(
                        "unknown header qualifier `_{}` (Julius knows _P, _V, _M)",
                        char::from(o)
                    ));
                }
                None => return Err("header qualifiers end with a lone `_`".into()),
            }
        }
        (p, v, m)
    } else if magic.starts_with(b"JBINHMM") {
        return Err(format!(
            "unsupported binary HMM version header `{}` (Julius reads JBINHMM and JBINHMMV2)",
            String::from_utf8_lossy(magic).escape_debug()
        ));
    } else {
        return Err(not_binhmm(bytes));
    };

    let mut cond = AnalysisConditions::default();
    if embedded {
        read_value(&mut cur, &mut cond)?;
    }

    // Options.
    let w = |s: &'static str| move || s.to_string();
    let nstream = cur.i16(&w("the stream count"))?;
    let mut vsize = [0i16; MAX_STREAMS];
    for v in &mut vsize {
        *v = cur.i16(&w("the stream sizes"))?;
    }
    let vec_size = cur.i16(&w("the vector size"))?;
    let cov = cur.i16(&w("the covariance kind"))?;
    let dur = cur.i16(&w("the duration kind"))?;
    let kind_code = cur.i16(&w("the parameter kind"))? as u16;
    if nstream != 1 {
        return Err(format!(
            "{nstream} streams: only single-stream models are supported"
        ));
    }
    if vec_size <= 0 || vec_size as usize > MAX_VEC_SIZE {
        return Err(format!(
            "vector size {vec_size} is out of range (1 to {MAX_VEC_SIZE})"
        ));
    }
    let vec_size = vec_size as usize;
    if vsize[0] as usize != vec_size || vsize[0] <= 0 {
        return Err(format!(
            "stream size {} differs from the vector size {vec_size}",
            vsize[0]
        ));
    }
    match cov {
        0 => {}
        1 => return Err("covariance kind INVDIAGC is not supported (Julius reads DIAGC)".into()),
        2 => return Err("full covariances (FULLC) are not supported".into()),
        c => {
            return Err(format!(
                "covariance kind {c} is not supported (only diagonal)"
            ));
        }
    }
    if dur != 0 {
        return Err(format!(
            "duration model kind {dur} is not supported (only NULLD)"
        ));
    }
    let kind = kind_from_code(kind_code)?;
    let derived = conditions_for(kind, vec_size)?;
    cond.kind = kind;
    cond.vec_size = vec_size;
    cond.cepstra = derived.cepstra;

    // Mixture tying.
    let tied = match cur.u8(&w("the tied-mixture flag"))? {
        0 => false,
        1 => true,
        t => return Err(format!("tied-mixture flag {t} is neither 0 nor 1")),
    };
    let max_mix = cur.i32(&w("the maximum mixture count"))?;
    if max_mix < 0 {
        return Err(format!("maximum mixture count {max_mix} is negative"));
    }

    // Transitions.
    let n_trans = cur.count(3, "transition matrices")?;
    let mut trans = Vec::with_capacity(n_trans);
    for t in 0..n_trans {
        let what = || format!("transition matrix {t}");
        let name = cur.name(&what)?;
        let n = cur.i16(&what)?;
        if n < 3 || n as usize > MAX_HMM_STATES {
            return Err(format!(
                "transition matrix {t}: {n} states (3 to {MAX_HMM_STATES} expected)"
            ));
        }
        let n = n as usize;
        let raw = cur.f32s(n * n, &what)?;
        let mut log_a = Vec::with_capacity(n * n);
        for &v in &raw {
            if v > 1e-4 {
                return Err(format!(
                    "transition matrix {t}: log10 probability {v} > 0 (probability above 1)"
                ));
            }
            log_a.push(log10_to_ln(v));
        }
        if let Some(nm) = &name
            && trans
                .iter()
                .any(|t: &Transitions| t.name.as_ref() == Some(nm))
        {
            return Err(format!(
                "transition matrix {t}: the name `{nm}` is used twice"
            ));
        }
        trans.push(Transitions { name, n, log_a });
    }

    // Variances: (1 / var, Σ ln var).
    let n_var = cur.count(3, "variance vectors")?;
    let mut vars: Vec<Vec<f32>> = Vec::with_capacity(n_var);
    for v in 0..n_var {
        let what = || format!("variance vector {v}");
        let _name = cur.name(&what)?;
        let len = cur.i16(&what)?;
        if len as usize != vec_size || len <= 0 {
            return Err(format!(
                "variance vector {v} has {len} elements, the vector size is {vec_size}"
            ));
        }
        let raw = cur.f32s(vec_size, &what)?;
        let mut inv = Vec::with_capacity(vec_size);
        for (k, &x) in raw.iter().enumerate() {
            let iv = if inverted {
                x
            } else {
                (1.0 / f64::from(x)) as f32
            };
            if x.is_nan() || x <= 0.0 || !iv.is_finite() || iv <= 0.0 {
                return Err(format!(
                    "variance vector {v}: element {k} ({x}{}) is not a positive finite variance",
                    if inverted { ", stored inverted" } else { "" }
                ));
            }
            inv.push(iv);
        }
        vars.push(inv);
    }

    // Gaussians.
    let n_dens = cur.count(11, "Gaussians")?;
    let mut gaussians = Vec::with_capacity(n_dens);
    for d in 0..n_dens {
        let what = || format!("Gaussian {d}");
        let _name = cur.name(&what)?;
        let len = cur.i16(&what)?;
        if len as usize != vec_size || len <= 0 {
            return Err(format!(
                "Gaussian {d} has a mean of {len} elements, the vector size is {vec_size}"
            ));
        }
        let mean = cur.f32s(vec_size, &what)?;
        let vid = cur.u32(&what)? as usize;
        let Some(inv_var) = vars.get(vid) else {
            return Err(format!(
                "Gaussian {d} refers to variance {vid}, out of range ({n_var} variances)"
            ));
        };
        let gconst = cur.f32(&what)?;
        gaussians.push(Gaussian {
            mean,
            inv_var: inv_var.clone(),
            gconst: -0.5 * gconst,
        });
    }
    drop(vars);

    // Tied-mixture codebooks.
    let mut codebooks: Vec<Vec<Option<usize>>> = Vec::new();
    if tied {
        let n_cb = cur.count(5, "tied-mixture codebooks")?;
        codebooks.reserve(n_cb);
        for c in 0..n_cb {
            let what = || format!("codebook {c}");
            let _name = cur.name(&what)?;
            let num = cur.i32(&what)?;
            if num <= 0 || num > i32::from(i16::MAX) {
                return Err(format!("codebook {c} has {num} Gaussians"));
            }
            let raw = cur.take(num as usize * 4, &what)?;
            codebooks.push(
                raw.chunks_exact(4)
                    .map(|b| {
                        let d = u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as usize;
                        (d < n_dens).then_some(d)
                    })
                    .collect(),
            );
        }
    }

    // Mixture pdf macros.
    let mut pdfs = Vec::new();
    if mpdf_macro {
        let n_pdf = cur.count(5, "mixture pdfs")?;
        pdfs.reserve(n_pdf);
        for m in 0..n_pdf {
            let what = || format!("mixture pdf {m}");
            let name = cur.name(&what)?;
            let stream = cur.i16(&what)?;
            if stream != 0 {
                return Err(format!(
                    "mixture pdf {m} belongs to stream {stream}, the model has one stream"
                ));
            }
            let pdf = read_pdf(&mut cur, &what, n_dens, &codebooks, tied)?;
            pdfs.push((name, pdf));
        }
    }

    // States.
    let n_states = cur.count(if mpdf_macro { 5 } else { 7 }, "states")?;
    let mut states = Vec::with_capacity(n_states);
    let mut shared = vec![None; codebooks.len()];
    for s in 0..n_states {
        let what = || format!("state {s}");
        let name = cur.name(&what)?;
        let state = if mpdf_macro {
            let mid = cur.u32(&what)? as usize;
            let Some((_, pdf)) = pdfs.get(mid) else {
                return Err(format!(
                    "state {s} refers to mixture pdf {mid}, out of range ({} pdfs)",
                    pdfs.len()
                ));
            };
            build_state(name, pdf, &gaussians, &codebooks, &mut shared, &what)?
        } else {
            let pdf = read_pdf(&mut cur, &what, n_dens, &codebooks, tied)?;
            build_state(name, &pdf, &gaussians, &codebooks, &mut shared, &what)?
        };
        states.push(state);
    }
    drop(gaussians);

    // HMMs.
    let n_hmm = cur.count(11, "HMMs")?;
    let mut hmms = Vec::with_capacity(n_hmm);
    for h in 0..n_hmm {
        let what = || format!("HMM {h}");
        let name = cur
            .name(&what)?
            .ok_or_else(|| format!("HMM {h} has no name"))?;
        let what = || format!("HMM {h} `{name}`");
        let n = cur.i16(&what)?;
        if n < 3 || n as usize > MAX_HMM_STATES {
            return Err(format!(
                "{}: {n} states (3 to {MAX_HMM_STATES} expected)",
                what()
            ));
        }
        let n = n as usize;
        let raw = cur.take(n * 4, &what)?;
        let mut ids = Vec::with_capacity(n - 2);
        for (k, b) in raw.chunks_exact(4).enumerate() {
            let sid = u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as usize;
            let emitting = k != 0 && k != n - 1;
            if emitting {
                if sid >= n_states {
                    return Err(format!(
                        "{}: emitting state {k} refers to state {sid}, out of range ({n_states} states)",
                        what()
                    ));
                }
                ids.push(sid);
            } else if sid < n_states {
                return Err(format!(
                    "{}: the non-emitting {} state refers to state {sid}",
                    what(),
                    if k == 0 { "entry" } else { "exit" }
                ));
            }
        }
        let tid = cur.u32(&what)? as usize;
        let Some(tr) = trans.get(tid) else {
            return Err(format!(
                "{}: transition matrix {tid} out of range ({n_trans} matrices)",
                what()
            ));
        };
        if tr.n != n {
            return Err(format!(
                "{}: {n} states but its transition matrix {tid} is {}×{}",
                what(),
                tr.n,
                tr.n
            ));
        }
        hmms.push(Hmm {
            name,
            states: ids,
            trans: tr.clone(),
        });
    }
    if cur.remaining() != 0 {
        return Err(format!(
            "{} unexpected bytes after the last HMM (byte {})",
            cur.remaining(),
            cur.pos
        ));
    }
    // Julius writes the HMMs in reverse of their definition order.
    hmms.reverse();

    let model = AcousticModel {
        conditions: cond,
        hmms,
        states,
    };
    check_model(&model)?;
    Ok(model)
}

fn not_binhmm(bytes: &[u8]) -> String {
    let head: String = bytes
        .iter()
        .take(8)
        .map(|&b| {
            if b.is_ascii_graphic() {
                char::from(b).to_string()
            } else {
                format!("\\x{b:02x}")
            }
        })
        .collect();
    if bytes.is_empty() {
        "empty file: not a Julius binary HMM".into()
    } else {
        format!("not a Julius binary HMM (starts with `{head}`, expected JBINHMM)")
    }
}

/// The checks every model passes, whichever file it came from: unique non-empty HMM names, state
/// indices in range, transition matrices of `states + 2` with rows summing to 1 (in probability,
/// all but the exit row) and no arc into the entry, Gaussians of the model's vector size with
/// finite values and positive inverse variances, mixture log weights ≤ 0 with at least one
/// non-zero weight.
pub(crate) fn check_model(model: &AcousticModel) -> Res<()> {
    let dim = model.conditions.vec_size;
    if dim == 0 {
        return Err("vector size 0".into());
    }
    if model.hmms.is_empty() {
        return Err("no HMM".into());
    }
    for (s, st) in model.states.iter().enumerate() {
        if st.mixtures.is_empty() || st.mixtures.len() != st.log_weights.len() {
            return Err(format!("state {s} has no mixture or mismatched weights"));
        }
        if st.log_weights.iter().all(|w| *w == f32::NEG_INFINITY) {
            return Err(format!("state {s}: every mixture weight is zero"));
        }
        if st.log_weights.iter().any(|w| w.is_nan() || *w > 1e-3) {
            return Err(format!("state {s}: a mixture weight is not a probability"));
        }
        let total: f64 = st.log_weights.iter().map(|w| f64::from(*w).exp()).sum();
        if (total - 1.0).abs() > ROW_SUM_TOLERANCE {
            return Err(format!(
                "state {s}: mixture weights sum to {total:.4}, not 1"
            ));
        }
        for (k, g) in st.mixtures.iter().enumerate() {
            if g.mean.len() != dim || g.inv_var.len() != dim {
                return Err(format!(
                    "state {s}, mixture {k}: {} / {} elements, the vector size is {dim}",
                    g.mean.len(),
                    g.inv_var.len()
                ));
            }
            if !g.gconst.is_finite()
                || g.mean.iter().any(|v| !v.is_finite())
                || g.inv_var.iter().any(|v| !(v.is_finite() && *v > 0.0))
            {
                return Err(format!(
                    "state {s}, mixture {k}: non-finite or non-positive values"
                ));
            }
        }
    }
    let bad_name = |n: &str| {
        n.is_empty()
            || n.chars()
                .any(|c| c.is_whitespace() || c.is_control() || c == '"')
    };
    if let Some(n) = model
        .states
        .iter()
        .filter_map(|s| s.name.as_deref())
        .find(|n| bad_name(n))
    {
        return Err(format!(
            "state name {n:?} is empty or holds a space, control character or quote"
        ));
    }
    let mut state_names = std::collections::HashSet::new();
    for (s, st) in model.states.iter().enumerate() {
        if let Some(n) = &st.name
            && !state_names.insert(n.as_str())
        {
            return Err(format!("state {s}: the name `{n}` is used twice"));
        }
    }
    let mut names = std::collections::HashSet::new();
    for h in &model.hmms {
        if bad_name(&h.name) {
            return Err(format!(
                "HMM name {:?} is empty or holds a space, control character or quote",
                h.name
            ));
        }
        if let Some(n) = h.trans.name.as_deref().filter(|n| bad_name(n)) {
            return Err(format!(
                "transition name {n:?} is empty or holds a space, control character or quote"
            ));
        }
        if !names.insert(h.name.as_str()) {
            return Err(format!("HMM `{}` is defined twice", h.name));
        }
        if h.states.is_empty() {
            return Err(format!("HMM `{}` has no emitting state", h.name));
        }
        if let Some(&s) = h.states.iter().find(|&&s| s >= model.states.len()) {
            return Err(format!(
                "HMM `{}` refers to state {s}, out of range ({} states)",
                h.name,
                model.states.len()
            ));
        }
        let t = &h.trans;
        if t.n != h.states.len() + 2 || t.log_a.len() != t.n * t.n {
            return Err(format!(
                "HMM `{}`: {} emitting states but a {}×{} transition matrix",
                h.name,
                h.states.len(),
                t.n,
                t.n
            ));
        }
        for from in 0..t.n {
            let row = &t.log_a[from * t.n..(from + 1) * t.n];
            if row.iter().any(|v| v.is_nan() || *v > 1e-3) {
                return Err(format!(
                    "HMM `{}`: transition row {from} holds a value that is not a log probability",
                    h.name
                ));
            }
            if from == t.n - 1 {
                continue;
            }
            let sum: f64 = row.iter().map(|v| f64::from(*v).exp()).sum();
            if (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
                return Err(format!(
                    "HMM `{}`: transition row {from} sums to {sum:.4} in probability, not 1",
                    h.name
                ));
            }
        }
        if (0..t.n).any(|from| t.get(from, 0) != f32::NEG_INFINITY) {
            return Err(format!(
                "HMM `{}`: a transition enters the entry state",
                h.name
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log10_conversion() {
        assert_eq!(log10_to_ln(-1.0e6), f32::NEG_INFINITY);
        assert!((log10_to_ln(-1.0) - (0.1f32).ln()).abs() < 1e-6);
        assert_eq!(log10_to_ln(0.0), 0.0);
    }

    #[test]
    fn kind_codes() {
        let k = kind_from_code(0x09c6).unwrap();
        assert_eq!(
            k,
            ParamKind {
                base: 6,
                energy: true,
                no_abs_energy: true,
                delta: true,
                accel: false,
                cmn: true,
                c0: false
            }
        );
        assert_eq!(base_coefficients(k, 25).unwrap(), 12);
        assert!(base_coefficients(k, 26).is_err());
        assert!(kind_from_code(0x0406).is_err());
        assert!(kind_from_code(0x003f).is_err());
    }

    #[test]
    fn headers() {
        let p = Path::new("x.binhmm");
        for (bytes, needle) in [
            (&b""[..], "empty"),
            (b"HTK hmm\0", "not a Julius binary HMM"),
            (b"JBINHMMV3\0", "unsupported binary HMM version"),
            (b"JBINHMMV2\0_Q\0", "unknown header qualifier"),
            (b"JBINHMM\n\0\0\x01", "truncated"),
            (b"\x1f\x8b\x08", "gzip"),
        ] {
            let e = read_binhmm(bytes, p).unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
            assert!(e.starts_with("x.binhmm: "), "{e}");
        }
    }
}
