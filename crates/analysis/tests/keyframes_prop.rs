//! Keyframe reduction: the bound always holds, and the DP never needs more keys than greedy.

use kuchipaku_analysis::Track;
use kuchipaku_analysis::keyframes::{reduce, reduce_greedy};
use proptest::prelude::*;

fn track_of(rows: Vec<Vec<f32>>) -> Track {
    let mut t = Track::zeros(30.0, rows.len(), rows.len() as f64 / 30.0);
    let ch = rows.first().map_or(0, Vec::len);
    t.shapes.truncate(ch);
    t.weights = rows;
    t
}

/// Curves that look like lip sync: smooth-ish random walks clamped to 0..1, with jumps.
fn curves() -> impl Strategy<Value = Vec<Vec<f32>>> {
    (1usize..=6, 1usize..160).prop_flat_map(|(ch, n)| {
        prop::collection::vec(prop::collection::vec(-0.3f32..0.3, ch), n).prop_map(move |steps| {
            let mut cur = vec![0.0f32; ch];
            steps
                .into_iter()
                .map(|s| {
                    for (c, d) in cur.iter_mut().zip(s) {
                        *c = (*c + d).clamp(0.0, 1.0);
                    }
                    cur.clone()
                })
                .collect()
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn bound_holds_and_never_worse_than_greedy(rows in curves(), e in prop::sample::select(vec![0.0f32, 0.001, 0.02, 0.05, 0.2])) {
        let t = track_of(rows);
        let k = reduce(&t, e);
        let g = reduce_greedy(&t, e);
        prop_assert!(k.max_deviation(&t) <= e, "dev {} > {}", k.max_deviation(&t), e);
        prop_assert!(g.max_deviation(&t) <= e);
        prop_assert!(k.frames.len() <= g.frames.len());
        prop_assert_eq!(k.frames.first().copied(), Some(0));
        prop_assert_eq!(k.frames.last().copied(), Some(t.len() as u32 - 1));
        prop_assert!(k.frames.windows(2).all(|w| w[0] < w[1]));
        for s in &k.shapes {
            prop_assert_eq!(s.keys.len(), k.frames.len());
        }
    }

    /// Brute force on tiny inputs: no key set with fewer keys meets the bound.
    #[test]
    fn optimal_on_small_inputs(rows in prop::collection::vec(prop::collection::vec(0.0f32..1.0, 2), 2..11), e in 0.0f32..0.3) {
        let t = track_of(rows);
        let n = t.len();
        let best = reduce(&t, e).frames.len();
        // Every subset containing both ends, by size.
        for mask in 0u32..(1 << (n - 2)) {
            let mut frames = vec![0u32];
            frames.extend((1..n - 1).filter(|i| mask & (1 << (i - 1)) != 0).map(|i| i as u32));
            frames.push(n as u32 - 1);
            if frames.len() >= best {
                continue;
            }
            let ok = (0..n).all(|f| {
                let i = frames.partition_point(|&k| k as usize <= f) - 1;
                if frames[i] as usize == f { return true; }
                let (a, b) = (frames[i] as usize, frames[i + 1] as usize);
                (0..2).all(|c| {
                    let x = (f - a) as f64 / (b - a) as f64;
                    let v = f64::from(t.weights[a][c]) + x * (f64::from(t.weights[b][c]) - f64::from(t.weights[a][c]));
                    // Strictly inside the bound minus the reducer's guard: then it must have found it.
                    (v - f64::from(t.weights[f][c])).abs() <= f64::from(e) - 2e-6
                })
            });
            prop_assert!(!ok, "{frames:?} has fewer keys than {best}");
        }
    }
}
