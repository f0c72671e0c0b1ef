//! A face set up once for lip sync: its morph-target names, its character mapping and the
//! artist's scene, from which each line's player is made.

use crate::convention::character_for;
use crate::error::{Error, Result};
use crate::live::LivePlayer;
use crate::player::TrackPlayer;
use kuchipaku_analysis::Track;
use kuchipaku_analysis::stream::StreamAnalyzer;
use kuchipaku_morph::compose::Composition;
use kuchipaku_morph::{Character, Curve, Scene};

/// A face's morph targets (in the order the game's mesh or engine holds them), how kuchipaku's
/// mouth shapes and emotions map onto them, and the artist's γ/β/ΔM curves.
#[derive(Debug, Clone)]
pub struct Lipsync {
    targets: Vec<String>,
    character: Character,
    scene: Scene,
}

impl Lipsync {
    /// A face whose weights the game holds in the order of `target_names`, mapped by
    /// `character` (a mapping file: [`Character::load`]).
    pub fn new<S: AsRef<str>>(target_names: &[S], character: Character) -> Self {
        Self {
            targets: target_names.iter().map(|s| s.as_ref().to_owned()).collect(),
            character,
            scene: Scene::default(),
        }
    }

    /// A face whose names follow VRM 1, VRM 0, ARKit or ICT-FaceKit, with that convention's
    /// mapping ([`Convention`](crate::Convention)).
    pub fn for_targets<S: AsRef<str>>(target_names: &[S]) -> Result<Self> {
        let (_, character) = character_for(target_names)?;
        Ok(Self::new(target_names, character))
    }

    /// The artist's curves (from a project file: [`Project::load`](crate::Project::load)`(…)?.scene`).
    #[must_use]
    pub fn with_scene(mut self, scene: Scene) -> Self {
        self.scene = scene;
        self
    }

    /// The morph targets, in the order `write` fills its output.
    pub fn target_names(&self) -> &[String] {
        &self.targets
    }

    pub fn character(&self) -> &Character {
        &self.character
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// A player for one analysed line; every name is resolved here, not per frame.
    pub fn play(&self, track: Track) -> Result<TrackPlayer> {
        let frame = self.frame(&track.shapes)?;
        Ok(TrackPlayer::new(frame, track))
    }

    /// A player driven by live audio through the streaming analyser.
    pub fn live(&self, analyzer: StreamAnalyzer) -> Result<LivePlayer> {
        let frame = self.frame(&kuchipaku_analysis::default_shapes())?;
        Ok(LivePlayer::new(frame, analyzer))
    }

    fn frame(&self, shapes: &[String]) -> Result<Frame> {
        let emotions: Vec<&String> = self.scene.emotions.keys().collect();
        let tweaks: Vec<&String> = self.scene.target_tweaks.keys().collect();
        let composition =
            Composition::new(&self.character, &self.targets, shapes, &emotions, &tweaks);
        if composition.driven_target_count() == 0 {
            let example = self
                .character
                .mouth_shapes
                .values()
                .flat_map(|s| s.keys())
                .next()
                .cloned()
                .unwrap_or_default();
            return Err(Error::NothingMapped {
                targets: self.targets.len(),
                example,
            });
        }
        Ok(Frame {
            composition,
            gamma: self.scene.gamma.clone(),
            emotions: self.scene.emotions.values().cloned().collect(),
            tweaks: self.scene.target_tweaks.values().cloned().collect(),
            beta: vec![0.0; emotions.len()],
            dm: vec![0.0; tweaks.len()],
        })
    }
}

/// The per-frame work both players share: the curves at time `t`, then the composition.
#[derive(Debug, Clone)]
pub(crate) struct Frame {
    composition: Composition,
    gamma: Curve,
    emotions: Vec<Curve>,
    tweaks: Vec<Curve>,
    /// Scratch for β_j(t) and Δm(t), sized once.
    beta: Vec<f32>,
    dm: Vec<f32>,
}

impl Frame {
    pub(crate) fn target_count(&self) -> usize {
        self.composition.target_count()
    }

    pub(crate) fn write(&mut self, alpha: &[f32], t: f64, out: &mut [f32]) -> Result<()> {
        let need = self.composition.target_count();
        if out.len() < need {
            return Err(Error::BufferTooSmall {
                need,
                have: out.len(),
            });
        }
        for (b, c) in self.beta.iter_mut().zip(&self.emotions) {
            *b = c.eval(t);
        }
        for (d, c) in self.dm.iter_mut().zip(&self.tweaks) {
            *d = c.eval(t);
        }
        let gamma = self.gamma.eval(t);
        self.composition
            .compose(alpha, gamma, &self.beta, &self.dm, out)?;
        Ok(())
    }
}
