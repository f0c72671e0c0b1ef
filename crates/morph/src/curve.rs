//! Keyed curves over time: the artist's γ(t), β_j(t) and ΔM(t).

use serde::{Deserialize, Serialize};

/// How a key interpolates towards the next one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Interp {
    /// Hold this key's value until the next key.
    Step,
    /// Straight line to the next key.
    #[default]
    Linear,
    /// Smoothstep (ease in and out, zero slope at both keys).
    Smooth,
}

/// One key of a curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Key {
    /// Time in seconds.
    pub t: f64,
    pub value: f32,
    #[serde(default)]
    pub interp: Interp,
}

/// A piecewise curve. With no keys it evaluates to `default`; before the first key it holds the
/// first value, after the last key the last value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Curve {
    /// Keys sorted by time (kept sorted by every method here).
    pub keys: Vec<Key>,
    /// Value of a curve without keys.
    pub default: f32,
}

impl Curve {
    /// A curve with no keys that evaluates to `default` everywhere.
    pub fn constant(default: f32) -> Self {
        Self {
            keys: Vec::new(),
            default,
        }
    }

    /// Value at time `t` seconds.
    pub fn eval(&self, t: f64) -> f32 {
        let Some(first) = self.keys.first() else {
            return self.default;
        };
        if t <= first.t {
            return first.value;
        }
        // Index of the first key after t.
        let next = self.keys.partition_point(|k| k.t <= t);
        let Some(b) = self.keys.get(next) else {
            return self.keys.last().map_or(self.default, |k| k.value);
        };
        let a = &self.keys[next - 1];
        let span = b.t - a.t;
        if span <= 0.0 {
            return b.value;
        }
        let u = ((t - a.t) / span).clamp(0.0, 1.0) as f32;
        let u = match a.interp {
            Interp::Step => 0.0,
            Interp::Linear => u,
            Interp::Smooth => u * u * (3.0 - 2.0 * u),
        };
        a.value + (b.value - a.value) * u
    }

    /// Inserts a key, replacing one at the same time (within 1 µs). Returns its index.
    pub fn insert(&mut self, key: Key) -> usize {
        if let Some(i) = self.keys.iter().position(|k| (k.t - key.t).abs() < 1e-6) {
            self.keys[i] = key;
            return i;
        }
        let i = self.keys.partition_point(|k| k.t < key.t);
        self.keys.insert(i, key);
        i
    }

    /// Removes the key at `index`, if any.
    pub fn remove(&mut self, index: usize) -> Option<Key> {
        (index < self.keys.len()).then(|| self.keys.remove(index))
    }

    /// Moves key `index` to a new time and value, keeping the keys sorted. Returns its new index.
    pub fn move_key(&mut self, index: usize, t: f64, value: f32) -> Option<usize> {
        let mut key = self.remove(index)?;
        key.t = t;
        key.value = value;
        Some(self.insert(key))
    }

    /// Restores the sorted order after the keys were edited directly (e.g. after deserialising).
    pub fn sort(&mut self) {
        self.keys.sort_by(|a, b| a.t.total_cmp(&b.t));
    }
}

impl Default for Curve {
    fn default() -> Self {
        Self::constant(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(t: f64, value: f32, interp: Interp) -> Key {
        Key { t, value, interp }
    }

    #[test]
    fn evaluates_each_interpolation() {
        let mut c = Curve::constant(1.0);
        assert_eq!(c.eval(3.0), 1.0);
        c.insert(key(1.0, 0.0, Interp::Linear));
        c.insert(key(2.0, 1.0, Interp::Step));
        c.insert(key(3.0, 0.0, Interp::Smooth));
        c.insert(key(4.0, 1.0, Interp::Linear));
        assert_eq!(c.eval(0.0), 0.0);
        assert!((c.eval(1.25) - 0.25).abs() < 1e-6);
        assert_eq!(c.eval(2.9), 1.0);
        assert!((c.eval(3.5) - 0.5).abs() < 1e-6);
        assert!((c.eval(3.25) - 0.15625).abs() < 1e-6);
        assert_eq!(c.eval(9.0), 1.0);
    }

    #[test]
    fn insert_move_remove_keep_order() {
        let mut c = Curve::default();
        c.insert(key(2.0, 0.2, Interp::Linear));
        c.insert(key(1.0, 0.1, Interp::Linear));
        assert_eq!(c.insert(key(2.0, 0.3, Interp::Linear)), 1);
        assert_eq!(c.keys.len(), 2);
        assert_eq!(c.move_key(0, 5.0, 0.5), Some(1));
        assert_eq!(c.keys[0].t, 2.0);
        assert_eq!(c.remove(0).map(|k| k.value), Some(0.3));
        assert_eq!(c.remove(7), None);
    }
}
