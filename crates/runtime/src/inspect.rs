//! What a frame's weights say, for a log line or a debug overlay.

/// The `n` strongest targets of a frame above 0.01, strongest first, with their names
/// (`"?"` for an index past `names`).
///
/// ```
/// let names = ["jawOpen", "mouthClose", "mouthFunnel"].map(String::from);
/// let top = kuchipaku_runtime::strongest(&names, &[0.42, 0.0, 0.1], 3);
/// assert_eq!(top, [("jawOpen", 0.42), ("mouthFunnel", 0.1)]);
/// ```
pub fn strongest<'a>(names: &'a [String], weights: &[f32], n: usize) -> Vec<(&'a str, f32)> {
    let mut top: Vec<(usize, f32)> = weights
        .iter()
        .copied()
        .enumerate()
        .filter(|(_, w)| *w > 0.01)
        .collect();
    top.sort_by(|a, b| b.1.total_cmp(&a.1));
    top.truncate(n);
    top.into_iter()
        .map(|(k, w)| (names.get(k).map_or("?", String::as_str), w))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::strongest;

    #[test]
    fn strongest_first_faint_ones_left_out() {
        let names: Vec<String> = ["a", "b", "c", "d"].map(String::from).to_vec();
        let w = [0.2, 0.9, 0.005, 0.5, 0.7];
        assert_eq!(
            strongest(&names, &w, 3),
            [("b", 0.9), ("?", 0.7), ("d", 0.5)]
        );
        assert_eq!(strongest(&names, &w, 10).len(), 4);
        assert!(strongest(&names, &[0.0; 4], 3).is_empty());
    }
}
