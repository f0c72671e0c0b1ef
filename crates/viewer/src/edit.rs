//! Key editing on the scene's curves: insert, move (with snapping), delete, interpolation.
//! Pure functions on a [`Scene`], so the timeline's gestures and the tests share them.

use kuchipaku_morph::{Curve, Interp, Key, Scene};
use std::collections::BTreeSet;

/// Which editable curve: γ, one emotion's β, or one morph target's ΔM offset.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum CurveId {
    Gamma,
    Emotion(String),
    /// `Scene::target_tweaks`: an offset added to the target's composed weight.
    Target(String),
}

impl CurveId {
    pub fn label(&self) -> String {
        match self {
            CurveId::Gamma => "γ mouth gain".into(),
            CurveId::Emotion(e) => format!("β {e}"),
            CurveId::Target(t) => format!("ΔM {t}"),
        }
    }

    /// The value range the lane shows (keys may still go beyond, to the clamp).
    pub fn range(&self) -> (f32, f32) {
        match self {
            CurveId::Gamma => (0.0, 2.0),
            CurveId::Emotion(_) => (0.0, 1.0),
            CurveId::Target(_) => (-1.0, 1.0),
        }
    }
}

/// One key of one curve.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct KeyRef {
    pub curve: CurveId,
    pub index: usize,
}

pub type Selection = BTreeSet<KeyRef>;

pub fn curve<'a>(scene: &'a Scene, id: &CurveId) -> Option<&'a Curve> {
    match id {
        CurveId::Gamma => Some(&scene.gamma),
        CurveId::Emotion(e) => scene.emotions.get(e),
        CurveId::Target(t) => scene.target_tweaks.get(t),
    }
}

/// The curve, created (constant 0) when an emotion has none yet.
pub fn curve_mut<'a>(scene: &'a mut Scene, id: &CurveId) -> &'a mut Curve {
    match id {
        CurveId::Gamma => &mut scene.gamma,
        CurveId::Emotion(e) => scene.emotions.entry(e.clone()).or_default(),
        CurveId::Target(t) => scene.target_tweaks.entry(t.clone()).or_default(),
    }
}

/// The time of the frame centre nearest `t` (frame n is centred on `(n + 0.5) / fps`, as in
/// the track), so a snapped key's value is exactly what that frame gets.
pub fn snap_to_frame(t: f64, fps: f64) -> f64 {
    if !(fps.is_finite() && fps > 0.0) {
        return t;
    }
    ((t * fps - 0.5).round().max(0.0) + 0.5) / fps
}

/// Inserts (or replaces, at the same time) a key. Returns its reference.
pub fn insert_key(scene: &mut Scene, id: &CurveId, t: f64, value: f32, interp: Interp) -> KeyRef {
    let t = if t.is_finite() { t.max(0.0) } else { 0.0 };
    let value = if value.is_finite() { value } else { 0.0 };
    let index = curve_mut(scene, id).insert(Key { t, value, interp });
    KeyRef {
        curve: id.clone(),
        index,
    }
}

/// Deletes the selected keys.
pub fn delete_keys(scene: &mut Scene, sel: &Selection) -> usize {
    let mut n = 0;
    // Highest index first, so earlier indices stay valid.
    for k in sel.iter().rev() {
        if let Some(c) = match &k.curve {
            CurveId::Gamma => Some(&mut scene.gamma),
            CurveId::Emotion(e) => scene.emotions.get_mut(e),
            CurveId::Target(t) => scene.target_tweaks.get_mut(t),
        } && c.remove(k.index).is_some()
        {
            n += 1;
        }
    }
    n
}

/// Sets the interpolation of the selected keys (towards the next key).
pub fn set_interp(scene: &mut Scene, sel: &Selection, interp: Interp) {
    for k in sel {
        if curve(scene, &k.curve).is_none() {
            continue;
        }
        if let Some(key) = curve_mut(scene, &k.curve).keys.get_mut(k.index) {
            key.interp = interp;
        }
    }
}

/// Moves the selected keys of `before` by `dt` seconds and `dv` (in units of each curve's lane
/// range: 1 = the whole lane). Key times snap to frames when `snap_fps` is set; values clamp to
/// the lane range. Returns the scene and the moved keys' new references.
pub fn move_keys(
    before: &Scene,
    sel: &Selection,
    dt: f64,
    dv_lanes: f32,
    snap_fps: Option<f64>,
) -> (Scene, Selection) {
    let mut scene = before.clone();
    let mut moved: Vec<(CurveId, Key)> = Vec::new();
    for k in sel {
        if let Some(key) = curve(before, &k.curve).and_then(|c| c.keys.get(k.index)) {
            let (lo, hi) = k.curve.range();
            let mut t = (key.t + dt).max(0.0);
            if let Some(fps) = snap_fps {
                t = snap_to_frame(t, fps);
            }
            let value = (key.value + dv_lanes * (hi - lo)).clamp(lo, hi);
            moved.push((k.curve.clone(), Key { t, value, ..*key }));
        }
    }
    delete_keys(&mut scene, sel);
    let mut new_sel = Selection::new();
    for (id, key) in moved {
        new_sel.insert(insert_key(&mut scene, &id, key.t, key.value, key.interp));
    }
    // Later inserts shift earlier keys' indices: look every moved key up again by time.
    let refs = new_sel
        .iter()
        .filter_map(|r| {
            let c = curve(&scene, &r.curve)?;
            let k = c.keys.get(r.index)?;
            Some((r.curve.clone(), k.t))
        })
        .collect::<Vec<_>>();
    let new_sel = refs
        .into_iter()
        .filter_map(|(id, t)| {
            let index = curve(&scene, &id)?
                .keys
                .iter()
                .position(|k| (k.t - t).abs() < 1e-9)?;
            Some(KeyRef { curve: id, index })
        })
        .collect();
    (scene, new_sel)
}

/// Drops references to keys that no longer exist (after undo, delete, reload).
pub fn prune(scene: &Scene, sel: &mut Selection) {
    sel.retain(|k| curve(scene, &k.curve).is_some_and(|c| k.index < c.keys.len()));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(id: CurveId, index: usize) -> Selection {
        [KeyRef { curve: id, index }].into_iter().collect()
    }

    #[test]
    fn snapping_goes_to_frame_centres() {
        assert!((snap_to_frame(0.0, 60.0) - 0.5 / 60.0).abs() < 1e-12);
        assert!((snap_to_frame(1.0, 10.0) - 1.05).abs() < 1e-12);
        assert!((snap_to_frame(1.04, 10.0) - 1.05).abs() < 1e-12);
        assert_eq!(snap_to_frame(0.3, 0.0), 0.3);
    }

    #[test]
    fn insert_move_delete_and_interp() {
        let mut s = Scene::default();
        let g = CurveId::Gamma;
        insert_key(&mut s, &g, 1.0, 1.0, Interp::Linear);
        let r = insert_key(&mut s, &g, 2.0, 0.5, Interp::Linear);
        assert_eq!(r.index, 1);
        // Drag the second key before the first: it becomes index 0, selection follows.
        let (moved, sel) = move_keys(&s, &one(g.clone(), 1), -1.5, 0.25, Some(10.0));
        assert_eq!(moved.gamma.keys.len(), 2);
        let k = moved.gamma.keys[0];
        assert!(
            (k.t - 0.55).abs() < 1e-9 && (k.value - 1.0).abs() < 1e-6,
            "{k:?}"
        );
        assert_eq!(sel, one(g.clone(), 0));
        // The original is untouched: the drag is recomputed from it every frame.
        assert_eq!(s.gamma.keys[1].t, 2.0);
        let mut m = moved;
        set_interp(&mut m, &sel, Interp::Step);
        assert_eq!(m.gamma.keys[0].interp, Interp::Step);
        assert_eq!(delete_keys(&mut m, &sel), 1);
        assert_eq!(m.gamma.keys.len(), 1);
        assert_eq!(m.gamma.keys[0].t, 1.0);
    }

    #[test]
    fn multi_select_moves_across_curves_and_clamps() {
        let mut s = Scene::default();
        let joy = CurveId::Emotion("joy".into());
        insert_key(&mut s, &CurveId::Gamma, 0.5, 1.9, Interp::Smooth);
        insert_key(&mut s, &joy, 0.5, 0.2, Interp::Linear);
        insert_key(&mut s, &joy, 1.0, 0.4, Interp::Linear);
        let sel: Selection = [
            KeyRef {
                curve: CurveId::Gamma,
                index: 0,
            },
            KeyRef {
                curve: joy.clone(),
                index: 0,
            },
            KeyRef {
                curve: joy.clone(),
                index: 1,
            },
        ]
        .into_iter()
        .collect();
        let (m, new_sel) = move_keys(&s, &sel, 0.25, 0.1, None);
        assert_eq!(new_sel.len(), 3);
        assert_eq!(m.gamma.keys[0].value, 2.0, "γ clamps to its lane");
        assert_eq!(m.gamma.keys[0].interp, Interp::Smooth);
        let j = &m.emotions["joy"].keys;
        assert!((j[0].t - 0.75).abs() < 1e-9 && (j[1].value - 0.5).abs() < 1e-6);
        let mut sel2 = new_sel;
        let mut m2 = m.clone();
        delete_keys(&mut m2, &sel2);
        prune(&m2, &mut sel2);
        assert!(sel2.is_empty());
    }
}
