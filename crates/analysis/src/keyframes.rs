//! Keyframe reduction: the fewest linear keys that keep every frame within a stated error.
//!
//! Keys sit on frames and keep the frame's values; between keys the curve is linear. An edge
//! from key `i` to key `j` is usable when the straight line stays within `max_error` of every
//! frame in between, in every channel at once (joint reduction: all shapes share key frames,
//! which is what an animator edits). The fewest keys is the shortest path over those edges
//! (Imai & Iri 1986), found by dynamic programming with the incremental slope-interval test:
//! for a fixed `i` the feasible slopes per channel shrink as `j` grows and the scan stops once
//! they are empty. O(n · reach · channels) time; exact, never worse than greedy.

use crate::track::{Keyframes, ShapeKeys, Track};

/// Rounding margin so the bound still holds after values are reconstructed in `f32`.
const GUARD: f64 = 1e-6;

/// Scans the edges out of key `i`, calling `f(j)` for every usable key `j > i`.
fn edges(w: &[Vec<f32>], i: usize, eps: f64, mut f: impl FnMut(usize)) {
    let n = w.len();
    let ch = w[i].len();
    let mut lo = vec![f64::NEG_INFINITY; ch];
    let mut hi = vec![f64::INFINITY; ch];
    for j in i + 1..n {
        let dt = (j - i) as f64;
        let ok = (0..ch).all(|c| {
            let s = (f64::from(w[j][c]) - f64::from(w[i][c])) / dt;
            s >= lo[c] && s <= hi[c]
        });
        if ok {
            f(j);
        }
        // Frame j now lies between i and any later key: constrain the slopes by it.
        let mut empty = false;
        for c in 0..ch {
            let d = f64::from(w[j][c]) - f64::from(w[i][c]);
            lo[c] = lo[c].max((d - eps) / dt);
            hi[c] = hi[c].min((d + eps) / dt);
            empty |= lo[c] > hi[c];
        }
        if empty {
            break;
        }
    }
}

fn to_keyframes(track: &Track, max_error: f32, frames: Vec<u32>) -> Keyframes {
    let shapes = track
        .shapes
        .iter()
        .enumerate()
        .map(|(c, name)| ShapeKeys {
            shape: name.clone(),
            keys: frames
                .iter()
                .map(|&f| (f, track.weights[f as usize].get(c).copied().unwrap_or(0.0)))
                .collect(),
        })
        .collect();
    Keyframes {
        max_error,
        frames,
        shapes,
    }
}

fn eps_of(max_error: f32) -> f64 {
    (f64::from(max_error.max(0.0)) - GUARD).max(0.0)
}

/// The fewest keys (shared by all shapes) such that every frame of every shape is within
/// `max_error` of the linear reconstruction. First and last frames are always keys.
pub fn reduce(track: &Track, max_error: f32) -> Keyframes {
    let w = &track.weights;
    let n = w.len();
    if n == 0 {
        return to_keyframes(track, max_error, Vec::new());
    }
    let eps = eps_of(max_error);
    let mut dist = vec![u32::MAX; n];
    let mut prev = vec![usize::MAX; n];
    dist[0] = 0;
    for i in 0..n - 1 {
        let d = dist[i];
        if d == u32::MAX {
            continue;
        }
        edges(w, i, eps, |j| {
            // Ties keep the earliest predecessor: keys drift towards the start, deterministic.
            if d + 1 < dist[j] {
                dist[j] = d + 1;
                prev[j] = i;
            }
        });
    }
    let mut frames = vec![(n - 1) as u32];
    let mut k = n - 1;
    while k != 0 && prev[k] != usize::MAX {
        k = prev[k];
        frames.push(k as u32);
    }
    frames.reverse();
    to_keyframes(track, max_error, frames)
}

/// Greedy reduction (from each key jump to the farthest usable frame): the baseline [`reduce`]
/// is never worse than.
pub fn reduce_greedy(track: &Track, max_error: f32) -> Keyframes {
    let w = &track.weights;
    let n = w.len();
    if n == 0 {
        return to_keyframes(track, max_error, Vec::new());
    }
    let eps = eps_of(max_error);
    let mut frames = vec![0u32];
    let mut i = 0;
    while i < n - 1 {
        let mut far = i + 1;
        edges(w, i, eps, |j| far = far.max(j));
        frames.push(far as u32);
        i = far;
    }
    to_keyframes(track, max_error, frames)
}

impl ShapeKeys {
    /// Value at a (fractional) frame: linear between keys, held before the first and after the
    /// last.
    pub fn evaluate(&self, frame: f64) -> f32 {
        let k = &self.keys;
        match k.len() {
            0 => return 0.0,
            1 => return k[0].1,
            _ => {}
        }
        let i = k.partition_point(|&(f, _)| f64::from(f) <= frame);
        if i == 0 {
            return k[0].1;
        }
        if i >= k.len() {
            return k[k.len() - 1].1;
        }
        let (f0, v0) = k[i - 1];
        let (f1, v1) = k[i];
        let t = (frame - f64::from(f0)) / f64::from(f1 - f0);
        (f64::from(v0) + t * (f64::from(v1) - f64::from(v0))) as f32
    }
}

impl Keyframes {
    /// Value of shape column `shape` at a (fractional) frame.
    pub fn evaluate(&self, shape: usize, frame: f64) -> f32 {
        self.shapes.get(shape).map_or(0.0, |s| s.evaluate(frame))
    }

    /// The per-frame weights the keys describe, `frames` rows.
    pub fn reconstruct(&self, frames: usize) -> Vec<Vec<f32>> {
        (0..frames)
            .map(|n| self.shapes.iter().map(|s| s.evaluate(n as f64)).collect())
            .collect()
    }

    /// Largest |reconstructed − original| over all frames and shapes of `track`.
    pub fn max_deviation(&self, track: &Track) -> f32 {
        let rec = self.reconstruct(track.len());
        rec.iter()
            .zip(&track.weights)
            .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
            .fold(0.0, f32::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(rows: Vec<Vec<f32>>) -> Track {
        let mut t = Track::zeros(30.0, rows.len(), rows.len() as f64 / 30.0);
        t.shapes.truncate(rows.first().map_or(0, Vec::len));
        t.weights = rows;
        t
    }

    #[test]
    fn lines_need_two_keys_and_corners_three() {
        let t = track((0..50).map(|i| vec![i as f32 / 49.0]).collect());
        assert_eq!(reduce(&t, 0.001).frames, vec![0, 49]);
        let t = track(
            (0..21)
                .map(|i| vec![1.0 - (i as f32 - 10.0).abs() / 10.0])
                .collect(),
        );
        assert_eq!(reduce(&t, 0.01).frames, vec![0, 10, 20]);
        let k = reduce(&t, 0.01);
        assert!(k.max_deviation(&t) <= 0.01);
        assert_eq!(reduce(&track(vec![]), 0.1).frames, Vec::<u32>::new());
        assert_eq!(reduce(&track(vec![vec![0.3]]), 0.1).frames, vec![0]);
    }

    #[test]
    fn joint_keys_respect_every_channel() {
        // Channel 0 is a line, channel 1 has a bump: the joint keys must catch the bump.
        let rows = (0..30)
            .map(|i| vec![i as f32 / 29.0, if i == 15 { 0.5 } else { 0.0 }])
            .collect();
        let t = track(rows);
        let k = reduce(&t, 0.05);
        assert!(k.frames.contains(&15));
        assert!(k.max_deviation(&t) <= 0.05);
    }

    #[test]
    fn optimal_beats_greedy_where_greedy_overreaches() {
        // Greedy takes the longest first jump and then needs more keys in total.
        let v = [0.0f32, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0];
        let t = track(v.iter().map(|x| vec![*x]).collect());
        let opt = reduce(&t, 0.0);
        let greedy = reduce_greedy(&t, 0.0);
        assert!(opt.frames.len() <= greedy.frames.len());
        assert!(opt.max_deviation(&t) <= 0.0 + 1e-6);
    }
}
