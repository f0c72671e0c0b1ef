//! LPC against a known AR process, roots against known polynomials.

use kuchipaku_analysis::lpc::{autocorrelation_lpc, burg, levinson};
use kuchipaku_analysis::roots::roots;

/// x[n] = −a1 x[n−1] − a2 x[n−2] − … + e[n], with a deterministic white-ish excitation.
fn ar_process(a: &[f64], n: usize) -> Vec<f64> {
    let mut x = vec![0.0; n];
    let mut seed = 12345u64;
    for i in 0..n {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let e = ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5;
        let mut v = e;
        for (k, ak) in a.iter().enumerate().skip(1) {
            if i >= k {
                v -= ak * x[i - k];
            }
        }
        x[i] = v;
    }
    x
}

// Poles at 0.95·e^{±j0.3} and 0.9·e^{±j1.2}: A(z) = (1 − 2r cos θ z⁻¹ + r² z⁻²)·(…).
fn known_a() -> Vec<f64> {
    let q = |r: f64, th: f64| [1.0, -2.0 * r * th.cos(), r * r];
    let (p, s) = (q(0.95, 0.3), q(0.9, 1.2));
    let mut a = vec![0.0; 5];
    for i in 0..3 {
        for j in 0..3 {
            a[i + j] += p[i] * s[j];
        }
    }
    a
}

#[test]
fn burg_recovers_ar_coefficients() {
    let a = known_a();
    let x = ar_process(&a, 20000);
    let m = burg(&x, 4).expect("burg");
    for (got, want) in m.a.iter().zip(&a) {
        assert!((got - want).abs() < 0.02, "burg {:?} vs {a:?}", m.a);
    }
    // Error power of a uniform(−0.5, 0.5) excitation is 1/12.
    assert!((m.error - 1.0 / 12.0).abs() < 0.01, "error {}", m.error);
}

#[test]
fn levinson_recovers_ar_coefficients() {
    let a = known_a();
    let x = ar_process(&a, 20000);
    let m = autocorrelation_lpc(&x, 4).expect("levinson");
    for (got, want) in m.a.iter().zip(&a) {
        assert!((got - want).abs() < 0.03, "levinson {:?} vs {a:?}", m.a);
    }
}

#[test]
fn lpc_rejects_silence_and_short_frames() {
    assert!(burg(&[0.0; 100], 10).is_none());
    assert!(burg(&[1.0; 5], 10).is_none());
    assert!(levinson(&[0.0, 0.0, 0.0]).is_none());
    assert!(autocorrelation_lpc(&[0.0; 64], 8).is_none());
}

#[test]
fn roots_of_known_polynomials() {
    // (z − 1)(z − 2)(z − 3) = z³ − 6z² + 11z − 6
    let mut r: Vec<f64> = roots(&[1.0, -6.0, 11.0, -6.0])
        .iter()
        .map(|z| z.re)
        .collect();
    r.sort_by(f64::total_cmp);
    for (g, w) in r.iter().zip([1.0, 2.0, 3.0]) {
        assert!((g - w).abs() < 1e-10, "{r:?}");
    }
    // The AR polynomial above: its roots are the poles we built it from.
    let z = roots(&known_a());
    assert_eq!(z.len(), 4);
    for (rad, th) in [(0.95f64, 0.3f64), (0.9, 1.2)] {
        let hit = z
            .iter()
            .any(|z| (z.norm() - rad).abs() < 1e-9 && (z.im.atan2(z.re) - th).abs() < 1e-9);
        assert!(hit, "pole {rad}∠{th} missing from {z:?}");
    }
    // Degree 12 with widely spread roots, checked by residual.
    let want: Vec<f64> = (1..=12).map(|k| 0.1 * k as f64 - 0.65).collect();
    let mut c = vec![1.0];
    for w in &want {
        let mut n = vec![0.0; c.len() + 1];
        for (i, ci) in c.iter().enumerate() {
            n[i] += ci;
            n[i + 1] -= ci * w;
        }
        c = n;
    }
    let mut got: Vec<f64> = roots(&c).iter().map(|z| z.re).collect();
    got.sort_by(f64::total_cmp);
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() < 1e-6, "{got:?}");
    }
    assert!(roots(&[]).is_empty());
    assert!(roots(&[0.0, 0.0, 5.0]).is_empty());
    assert!(roots(&[1.0, f64::NAN, 1.0]).is_empty());
}

#[test]
fn aberth_matches_laguerre_cold_and_warm() {
    use kuchipaku_analysis::roots::roots_from;
    let key = |z: &kuchipaku_analysis::roots::Complex64| (z.im.atan2(z.re) * 1e6).round() as i64;
    let a = known_a();
    let mut want = roots(&a);
    want.sort_by_key(key);
    for init in [
        None,
        Some(want.iter().map(|z| z * 1.02).collect::<Vec<_>>()),
    ] {
        let mut got = roots_from(&a, init.as_deref());
        got.sort_by_key(key);
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            assert!((g - w).norm() < 1e-9, "{got:?} vs {want:?}");
        }
    }
    // A start of the wrong length is ignored, not trusted.
    assert_eq!(roots_from(&a, Some(&want[..2])).len(), 4);
}
