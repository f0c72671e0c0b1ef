//! Roots of real polynomials: Laguerre's method with deflation, then Newton polishing on the
//! undeflated polynomial (as Praat's `Roots_Polynomial_polish`), for a cold start; frame after
//! frame, [`roots_warm`] (Bairstow from the previous frame's quadratic factors).
//!
//! LPC polynomials have degree 8–14, where Laguerre converges in a handful of iterations from
//! any start, and complex roots come in conjugate pairs: a complex root is deflated together
//! with its conjugate as a real quadratic, so only half the roots are searched for.

pub use realfft::num_complex::Complex64;

/// All roots of `c[0]·zⁿ + c[1]·zⁿ⁻¹ + … + c[n]` (highest power first).
///
/// Complex roots are returned as conjugate pairs (both members). Leading zero coefficients are
/// ignored; an empty or constant polynomial has no roots. Non-finite coefficients give no roots.
pub fn roots(c: &[f64]) -> Vec<Complex64> {
    let start = c.iter().position(|v| *v != 0.0).unwrap_or(c.len());
    let c = &c[start..];
    if c.len() < 2 || c.iter().any(|v| !v.is_finite()) {
        return Vec::new();
    }
    let lead = c[0];
    let mut p: Vec<f64> = c.iter().map(|v| v / lead).collect();
    let mut out = Vec::with_capacity(p.len() - 1);
    while p.len() > 1 {
        let deg = p.len() - 1;
        if deg == 1 {
            out.push(Complex64::new(-p[1], 0.0));
            break;
        }
        if deg == 2 {
            quadratic(p[1], p[2], &mut out);
            break;
        }
        let mut x = Complex64::new(0.0, 0.0);
        laguerre(&p, &mut x);
        if x.im.abs() <= 1e-10 * x.re.abs().max(1e-300) {
            let r = x.re;
            out.push(Complex64::new(r, 0.0));
            // Synthetic division by (z − r).
            let mut b = p[0];
            for v in p.iter_mut().skip(1) {
                let t = *v + r * b;
                *v = t;
                b = t;
            }
            p.pop();
        } else {
            out.push(x);
            out.push(x.conj());
            // Division by z² − 2Re(x)·z + |x|².
            let (s, q) = (2.0 * x.re, x.norm_sqr());
            let mut quot = vec![0.0; deg - 1];
            let (mut b1, mut b2) = (0.0, 0.0);
            for (k, slot) in quot.iter_mut().enumerate() {
                let b = p[k] + s * b1 - q * b2;
                *slot = b;
                b2 = b1;
                b1 = b;
            }
            p = quot;
        }
    }
    for r in &mut out {
        polish(c, r);
    }
    out
}

fn quadratic(b: f64, c: f64, out: &mut Vec<Complex64>) {
    let disc = b * b - 4.0 * c;
    if disc >= 0.0 {
        // The numerically stable form: no cancellation between −b and √disc.
        let q = -0.5 * (b + b.signum() * disc.sqrt());
        let r1 = q;
        let r2 = if q != 0.0 { c / q } else { 0.0 };
        out.push(Complex64::new(r1, 0.0));
        out.push(Complex64::new(r2, 0.0));
    } else {
        let re = -0.5 * b;
        let im = 0.5 * (-disc).sqrt();
        out.push(Complex64::new(re, im));
        out.push(Complex64::new(re, -im));
    }
}

/// Value, first and half second derivative of a real polynomial at complex `x`.
fn horner(p: &[f64], x: Complex64) -> (Complex64, Complex64, Complex64, f64) {
    let mut b = Complex64::new(p[0], 0.0);
    let mut d = Complex64::new(0.0, 0.0);
    let mut f = Complex64::new(0.0, 0.0);
    // The rounding bound uses the L1 norm: within √2 of |·| and free of `hypot`, which would
    // otherwise be most of the cost of root finding.
    let abx = x.l1_norm();
    let mut err = b.l1_norm();
    for &coef in &p[1..] {
        f = x * f + d;
        d = x * d + b;
        b = x * b + coef;
        err = b.l1_norm() + abx * err;
    }
    (b, d, f, err * f64::EPSILON)
}

/// Laguerre iteration (Numerical Recipes `laguer`), with its limit-cycle breaking steps.
fn laguerre(p: &[f64], x: &mut Complex64) {
    const FRAC: [f64; 9] = [0.0, 0.5, 0.25, 0.75, 0.13, 0.38, 0.62, 0.88, 1.0];
    const MT: usize = 10;
    let m = (p.len() - 1) as f64;
    // Start off the real axis so complex roots are reachable.
    if *x == Complex64::new(0.0, 0.0) {
        *x = Complex64::new(0.0, 0.5);
    }
    for iter in 1..=80 {
        let (b, d, f, err) = horner(p, *x);
        if b.norm() <= err {
            return;
        }
        let g = d / b;
        let g2 = g * g;
        let h = g2 - 2.0 * f / b;
        let sq = ((m - 1.0) * (m * h - g2)).sqrt();
        let gp = g + sq;
        let gm = g - sq;
        let (abp, abm) = (gp.norm(), gm.norm());
        let den = if abp < abm { gm } else { gp };
        let dx = if abp.max(abm) > 0.0 {
            Complex64::new(m, 0.0) / den
        } else {
            let it = iter as f64;
            Complex64::new(it.cos(), it.sin()) * (1.0 + x.norm())
        };
        let x1 = *x - dx;
        if x1 == *x || !x1.re.is_finite() || !x1.im.is_finite() {
            return;
        }
        if iter % MT != 0 {
            *x = x1;
        } else {
            *x -= dx * FRAC[(iter / MT).min(8)];
        }
    }
}

/// Newton steps on the full polynomial while |p| keeps decreasing (at most 3: Laguerre on the
/// deflated polynomial is already close, one or two steps reach rounding level).
fn polish(p: &[f64], x: &mut Complex64) {
    let mut best = horner(p, *x).0.norm();
    for _ in 0..3 {
        let (v, d, _, _) = horner(p, *x);
        if d.norm() == 0.0 || v.norm() == 0.0 {
            return;
        }
        let cand = *x - v / d;
        let val = horner(p, cand).0.norm();
        if val.partial_cmp(&best) != Some(std::cmp::Ordering::Less) {
            return;
        }
        best = val;
        *x = cand;
    }
}

/// All roots by the Aberth–Ehrlich simultaneous iteration, started from `init` (e.g. the previous
/// frame's roots, which LPC poles barely move from) or from a circle. With a start, plain Newton
/// on each root goes first (see `newton_from`) and Aberth only finishes the roots Newton could
/// not. Falls back to [`roots`] when it does not converge. Same contract as [`roots`].
pub fn roots_from(c: &[f64], init: Option<&[Complex64]>) -> Vec<Complex64> {
    let start = c.iter().position(|v| *v != 0.0).unwrap_or(c.len());
    let c = &c[start..];
    let n = c.len().saturating_sub(1);
    if n < 3 || c.iter().any(|v| !v.is_finite()) {
        return roots(c);
    }
    let (z, done) = match init {
        Some(i) if i.len() == n && i.iter().all(|z| z.re.is_finite() && z.im.is_finite()) => {
            match newton_from(c, i) {
                Ok(z) => return z,
                Err(partial) => partial,
            }
        }
        _ => (
            (0..n)
                .map(|k| {
                    Complex64::from_polar(
                        0.9,
                        (k as f64 + 0.25) * 2.0 * std::f64::consts::PI / n as f64,
                    )
                })
                .collect(),
            vec![false; n],
        ),
    };
    aberth(c, z, done).unwrap_or_else(|| roots(c))
}

/// Aberth–Ehrlich iterations on the roots not yet `done`; `None` when they do not converge.
fn aberth(c: &[f64], mut z: Vec<Complex64>, mut done: Vec<bool>) -> Option<Vec<Complex64>> {
    let n = z.len();
    // Converged roots stop moving (a relative step of 1e-10 is 5e-7 Hz at a 5.5 kHz ceiling).
    for _ in 0..60 {
        let mut all = true;
        for i in 0..n {
            if done[i] {
                continue;
            }
            let (v, d, _, err) = horner(c, z[i]);
            if v.l1_norm() <= err {
                done[i] = true;
                continue;
            }
            let w = v / d;
            let mut s = Complex64::new(0.0, 0.0);
            for (j, zj) in z.iter().enumerate() {
                if j != i {
                    s += 1.0 / (z[i] - zj);
                }
            }
            let step = w / (1.0 - w * s);
            if !(step.re.is_finite() && step.im.is_finite()) {
                return None;
            }
            z[i] -= step;
            if step.l1_norm() < 1e-10 * z[i].l1_norm().max(1e-3) {
                done[i] = true;
            } else {
                all = false;
            }
        }
        if all {
            for r in &mut z {
                if r.im.abs() < 1e-10 * r.re.abs().max(1e-300) {
                    r.im = 0.0;
                }
            }
            return Some(z);
        }
    }
    None
}

/// Value and first derivative of a real polynomial at complex `x`.
fn horner1(p: &[f64], x: Complex64) -> (Complex64, Complex64) {
    let mut b = Complex64::new(p[0], 0.0);
    let mut d = Complex64::new(0.0, 0.0);
    for &coef in &p[1..] {
        d = x * d + b;
        b = x * b + coef;
    }
    (b, d)
}

/// Roots and "converged" flags for [`aberth`] to finish.
type Partial = (Vec<Complex64>, Vec<bool>);

/// The cheap warm start: plain Newton on the full polynomial from each root of `init` in the
/// upper half plane (real ones included), conjugates added at the end. LPC poles move little
/// between frames, so two or three steps per root suffice, a fifth of an Aberth sweep. The
/// result is accepted only when every start converged to a distinct root and the count is the
/// degree, which then proves it is the complete set. Otherwise the converged, distinct roots
/// (and their conjugates) are handed on as done, the others at their start.
fn newton_from(c: &[f64], init: &[Complex64]) -> std::result::Result<Vec<Complex64>, Partial> {
    let n = c.len() - 1;
    let half: Vec<Complex64> = init.iter().copied().filter(|z| z.im >= 0.0).collect();
    let weight = |z: &Complex64| if z.im > 0.0 { 2 } else { 1 };
    if half.iter().map(weight).sum::<usize>() != n {
        return Err((init.to_vec(), vec![false; n]));
    }
    let mut got = half.clone();
    let mut ok = vec![false; half.len()];
    for (z, ok) in got.iter_mut().zip(ok.iter_mut()) {
        for _ in 0..8 {
            let (v, d) = horner1(c, *z);
            let step = v / d;
            if !(step.re.is_finite() && step.im.is_finite()) {
                break;
            }
            *z -= step;
            // Quadratic convergence: after a step this small the error is below 1e-12.
            if step.l1_norm() < 1e-6 * z.l1_norm().max(1e-3) {
                *ok = true;
                break;
            }
        }
        if z.im < 0.0 {
            *z = z.conj();
        }
    }
    // A complex start that fell onto the real axis, or two starts that found the same root,
    // do not count as converged.
    for i in 0..got.len() {
        let a = got[i];
        let scale = a.l1_norm().max(1e-3);
        if (a.im > 0.0 && a.im < 1e-8 * scale) || (half[i].im == 0.0) != (a.im == 0.0) {
            ok[i] = false;
        }
        for j in 0..i {
            if ok[i] && ok[j] && (a - got[j]).l1_norm() < 1e-7 * scale {
                ok[i] = false;
            }
        }
    }
    let all = ok.iter().all(|v| *v);
    let mut z = Vec::with_capacity(n);
    let mut done = Vec::with_capacity(n);
    for ((g, h), k) in got.iter().zip(&half).zip(&ok) {
        let r = if *k { *g } else { *h };
        z.push(r);
        done.push(*k);
        if r.im > 0.0 {
            z.push(r.conj());
            done.push(*k);
        }
    }
    if all {
        return Ok(z);
    }
    // From a conjugate-symmetric start Aberth stays symmetric, so a real start could never
    // become a complex root (two real poles merging into a pair): nudge the open ones apart.
    let mut k = 1.0;
    for (r, d) in z.iter_mut().zip(&done) {
        if !d {
            *r *= Complex64::new(1.0, 0.01 * k);
            k += 1.0;
        }
    }
    Err((z, done))
}

/// All roots of a real polynomial (highest power first, as [`roots`]) by Bairstow's method,
/// warm-started from `quads`, the quadratic factors `z² + u·z + v` of the previous call, which
/// are replaced by this polynomial's. Bairstow works in real arithmetic on quadratic factors,
/// so two real poles turning into a conjugate pair between frames (which stalls a per-root
/// Newton) is no event for it, and each step costs a few multiply-adds per coefficient.
/// Without a usable start, or when an iteration does not converge, [`roots_from`] finds the
/// roots and the factors are rebuilt from them.
pub fn roots_warm(c: &[f64], quads: &mut Vec<(f64, f64)>) -> Vec<Complex64> {
    let start = c.iter().position(|v| *v != 0.0).unwrap_or(c.len());
    let c = &c[start..];
    let n = c.len().saturating_sub(1);
    if n < 3 || c.iter().any(|v| !v.is_finite()) {
        quads.clear();
        return roots(c);
    }
    // Narrow resonances first: they move least between frames, so they converge in a step or
    // two and deflate cleanly; the widest factor comes last and is solved directly.
    quads.sort_unstable_by(|p, q| narrowness(*q).total_cmp(&narrowness(*p)));
    if quads.len() == n / 2
        && let Some(z) = bairstow_all(c, quads)
    {
        return z;
    }
    let z = roots_from(c, None);
    *quads = factors_of(&z);
    if quads.len() != n / 2 {
        quads.clear();
    }
    z
}

/// How close a factor `z² + u·z + v`'s roots are to the unit circle: `v` = |z|² for a complex
/// pair, −1 for two real roots (never formants).
fn narrowness((u, v): (f64, f64)) -> f64 {
    if u * u < 4.0 * v { v } else { -1.0 }
}

/// Quadratic factors of a root set: conjugate pairs, then the real roots in adjacent pairs (an
/// odd one out is left for the linear factor).
fn factors_of(z: &[Complex64]) -> Vec<(f64, f64)> {
    let mut q: Vec<(f64, f64)> = z
        .iter()
        .filter(|r| r.im > 0.0)
        .map(|r| (-2.0 * r.re, r.norm_sqr()))
        .collect();
    let mut real: Vec<f64> = z.iter().filter(|r| r.im == 0.0).map(|r| r.re).collect();
    real.sort_by(f64::total_cmp);
    for p in real.chunks_exact(2) {
        q.push((-(p[0] + p[1]), p[0] * p[1]));
    }
    q
}

/// Largest degree [`bairstow_all`] handles in its fixed-size scratch.
const MAX_DEG: usize = 31;

/// Bairstow with deflation from the factors `quads` (updated in place); `None` if a factor
/// does not converge.
fn bairstow_all(c: &[f64], quads: &mut [(f64, f64)]) -> Option<Vec<Complex64>> {
    let n = c.len() - 1;
    if n > MAX_DEG {
        return None;
    }
    let lead = c[0];
    // Ascending coefficients, monic; deflated in place (`deg` shrinks by two per factor).
    let mut a = [0.0f64; MAX_DEG + 1];
    for (dst, v) in a.iter_mut().zip(c.iter().rev()) {
        *dst = v / lead;
    }
    let mut deg = n;
    let mut out = Vec::with_capacity(n);
    let nq = quads.len();
    for (qi, q) in quads.iter_mut().enumerate() {
        if qi + 1 == nq && deg == 2 {
            *q = (a[1] / a[2], a[0] / a[2]);
        } else {
            *q = bairstow(&mut a, deg, q.0, q.1)?;
            deg -= 2;
        }
        quadratic(q.0, q.1, &mut out);
    }
    if deg == 1 {
        out.push(Complex64::new(-a[0] / a[1], 0.0));
    }
    if out.len() != n {
        return None;
    }
    // No Newton polish on the undeflated polynomial: with steps below 1e-4 the factors are
    // right to about 1e-8 and deflation adds as little at these degrees (≤ 14); that is
    // 1e-4 Hz, and the polish cost a quarter of the root finding (measured).
    for r in &mut out {
        if r.im.abs() < 1e-10 * r.re.abs().max(1e-300) {
            r.im = 0.0;
        }
    }
    for i in 0..out.len() {
        if out[i].im < 0.0 && i > 0 && out[i - 1].im > 0.0 {
            out[i] = out[i - 1].conj();
        }
    }
    Some(out)
}

/// Bairstow iterations for the factor `z² + u·z + v` of the polynomial with ascending
/// coefficients `a[..=deg]` (degree ≥ 3). Returns the factor and leaves the quotient in
/// `a[..=deg − 2]`.
fn bairstow(a: &mut [f64; MAX_DEG + 1], deg: usize, mut u: f64, mut v: f64) -> Option<(f64, f64)> {
    let n = deg;
    let mut b = [0.0f64; MAX_DEG + 1];
    for _ in 0..30 {
        // b: quotient by the quadratic, (c, d) the remainder c·z + d; f: the same for b,
        // giving the partial derivatives. One fused loop on rolling scalars, so the two
        // recurrences overlap instead of waiting on memory.
        let (mut b1, mut b2, mut f1, mut f2) = (0.0, 0.0, 0.0, 0.0);
        for i in (0..n - 1).rev() {
            let bi = a[i + 2] - u * b1 - v * b2;
            let fi = b2 - u * f1 - v * f2;
            (b2, b1, f2, f1) = (b1, bi, f1, fi);
        }
        // Now b1 = b[0], b2 = b[1], f1 = f[0], f2 = f[1].
        let c = a[1] - u * b1 - v * b2;
        let d = a[0] - v * b1;
        let g = b2 - u * f1 - v * f2;
        let h = b1 - v * f1;
        let det = v * g * g + h * (h - u * g);
        if !(det.is_finite() && det != 0.0) {
            return None;
        }
        let du = (-h * c + g * d) / det;
        let dv = (-g * v * c + (g * u - h) * d) / det;
        u -= du;
        v -= dv;
        if !(u.is_finite() && v.is_finite()) {
            return None;
        }
        // Quadratic convergence: after a step this small the error is about 1e-8.
        if du.abs() + dv.abs() < 1e-4 * (1.0 + u.abs() + v.abs()) {
            for i in (0..n - 1).rev() {
                b[i] = a[i + 2] - u * b[i + 1] - v * b[i + 2];
            }
            a[..n - 1].copy_from_slice(&b[..n - 1]);
            a[n - 1..=n].fill(0.0);
            return Some((u, v));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(z: &Complex64) -> (i64, i64) {
        ((z.re * 1e6).round() as i64, (z.im * 1e6).round() as i64)
    }

    fn poly_of(z: &[Complex64]) -> Vec<f64> {
        let mut c = vec![Complex64::new(1.0, 0.0)];
        for r in z {
            let mut next = vec![Complex64::new(0.0, 0.0); c.len() + 1];
            for (i, v) in c.iter().enumerate() {
                next[i] += v;
                next[i + 1] -= v * r;
            }
            c = next;
        }
        c.iter().map(|v| v.re).collect()
    }

    fn pairs(spec: &[(f64, f64)], real: &[f64]) -> Vec<Complex64> {
        let mut z = Vec::new();
        for &(r, th) in spec {
            let p = Complex64::from_polar(r, th);
            z.push(p);
            z.push(p.conj());
        }
        z.extend(real.iter().map(|v| Complex64::new(*v, 0.0)));
        z
    }

    fn assert_same(mut got: Vec<Complex64>, mut want: Vec<Complex64>) {
        got.sort_by_key(key);
        want.sort_by_key(key);
        assert_eq!(got.len(), want.len(), "{got:?}");
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).norm() < 1e-8, "{got:?} vs {want:?}");
        }
    }

    #[test]
    fn warm_bairstow_follows_moving_roots_and_real_pairs_turning_complex() {
        let mut quads = Vec::new();
        // Frame 1: four pairs and two real roots; frame 2: the poles moved and the real roots
        // became a conjugate pair; frame 3 (odd degree): back to a cold start.
        let frames = [
            pairs(
                &[(0.97, 0.3), (0.95, 0.9), (0.9, 1.6), (0.85, 2.4)],
                &[0.6, -0.5],
            ),
            pairs(
                &[
                    (0.96, 0.32),
                    (0.95, 0.85),
                    (0.92, 1.65),
                    (0.86, 2.3),
                    (0.5, 0.1),
                ],
                &[],
            ),
            pairs(&[(0.96, 0.32), (0.95, 0.85)], &[0.3]),
        ];
        for want in frames {
            let got = roots_warm(&poly_of(&want), &mut quads);
            assert_same(got, want);
        }
        assert!(roots_warm(&[1.0, f64::NAN, 2.0, 1.0], &mut quads).is_empty());
    }
}
