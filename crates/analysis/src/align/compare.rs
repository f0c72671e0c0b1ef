//! Boundary-by-boundary comparison of two alignments of the same audio (an aligner against the
//! truth, or against another aligner).

use super::Alignment;

/// Differences `a − b` (seconds) of the boundaries the two alignments share: the end of every
/// segment but the last, where the phones on both sides of the boundary are the same in both.
/// The label sequences are matched by a longest common subsequence, so an extra optional pause
/// in one of them costs only the boundaries next to it.
pub fn boundary_differences(a: &Alignment, b: &Alignment) -> Vec<f64> {
    let (x, y) = (&a.segments, &b.segments);
    let (n, m) = (x.len(), y.len());
    let mut l = vec![vec![0u32; m + 1]; n + 1];
    for i in (0..n).rev() {
        for j in (0..m).rev() {
            l[i][j] = if x[i].phone == y[j].phone {
                l[i + 1][j + 1] + 1
            } else {
                l[i + 1][j].max(l[i][j + 1])
            };
        }
    }
    let mut pairs = Vec::new();
    let (mut i, mut j) = (0, 0);
    while i < n && j < m {
        if x[i].phone == y[j].phone {
            pairs.push((i, j));
            i += 1;
            j += 1;
        } else if l[i + 1][j] >= l[i][j + 1] {
            i += 1;
        } else {
            j += 1;
        }
    }
    pairs
        .windows(2)
        .filter(|w| w[1].0 == w[0].0 + 1 && w[1].1 == w[0].1 + 1)
        .map(|w| x[w[0].0].end - y[w[0].1].end)
        .collect()
}
