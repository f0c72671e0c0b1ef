//! What `render` and `export` share: a face, its character mapping, a track and the artist's
//! scene, turned into morph-target weights per frame.

use super::CliError;
use kuchipaku::analysis::Track;
use kuchipaku::morph::{Character, ControlRig, Face, Scene, compose};
use std::path::{Path, PathBuf};

/// Face, mapping, track and scene, loaded and checked against each other.
pub struct Posed {
    pub face: Face,
    pub character: Character,
    pub track: Track,
    pub scene: Scene,
    /// The viewer's mouth rig, when the scene moves control points (ΔM as control offsets).
    pub rig: Option<ControlRig>,
}

#[derive(Debug, clap::Args)]
pub struct FaceArgs {
    /// The face: glTF (.glb/.gltf) with named morph targets.
    #[arg(long)]
    pub face: PathBuf,
    /// The track from `kuchipaku analyze` (JSON).
    #[arg(long)]
    pub track: PathBuf,
    /// A viewer project whose γ/β curves and tweaks to apply.
    #[arg(long)]
    pub project: Option<PathBuf>,
    /// Character mapping (mouth shapes and emotions → morph targets). Default: `<face>.mapping.json`
    /// beside the face, else the face's VRM expressions.
    #[arg(long)]
    pub mapping: Option<PathBuf>,
}

impl FaceArgs {
    pub fn load(&self) -> Result<Posed, CliError> {
        let face = Face::load(&self.face)?;
        let character = match self.mapping.clone().or_else(|| default_mapping(&self.face)) {
            Some(m) => Character::load(&m)?,
            None => Character::from_vrm(&face).ok_or_else(|| {
                CliError::Usage(format!(
                    "{}: no character mapping: pass --mapping FILE (see assets/face/*.mapping.json), \
                     or use a VRM model with expressions",
                    self.face.display()
                ))
            })?,
        };
        let text = std::fs::read_to_string(&self.track).map_err(CliError::io(&self.track))?;
        let track = Track::from_json(&text)
            .map_err(|e| CliError::Usage(format!("{}: {e}", self.track.display())))?;
        let scene = match &self.project {
            Some(p) => kuchipaku::runtime::Project::load(p)?.scene,
            None => Scene::default(),
        };
        // The same rig the viewer builds for this face and mapping, so the point indices the
        // project keys mean the same vertices.
        let rig = if scene.control_tweaks.is_empty() {
            None
        } else {
            Some(ControlRig::for_mouth(&face, &character).map_err(|e| {
                CliError::Usage(format!(
                    "{}: the project moves control points, but {}: {e}",
                    self.project
                        .as_deref()
                        .unwrap_or(Path::new("project"))
                        .display(),
                    self.face.display()
                ))
            })?)
        };
        if let Some(r) = &rig
            && let Some(bad) = scene
                .control_tweaks
                .keys()
                .find(|&&j| j as usize >= r.points.len())
        {
            log::warn!(
                "{}: control point {bad} does not exist on this face ({} points): ignored",
                self.project
                    .as_deref()
                    .unwrap_or(Path::new("project"))
                    .display(),
                r.points.len()
            );
        }
        Ok(Posed {
            face,
            character,
            track,
            scene,
            rig,
        })
    }
}

impl Posed {
    /// Bounds of the part of the face the mouth shapes move.
    pub fn mouth_bounds(&self) -> Option<kuchipaku::morph::Bounds> {
        let targets: Vec<usize> = self
            .character
            .mouth_targets()
            .into_iter()
            .filter_map(|name| self.face.target_index(name))
            .collect();
        self.face.target_bounds(&targets, 0.2)
    }

    /// Control-point offsets ΔM_j at track frame `n` (empty without a rig).
    pub fn control_offsets(&self, n: usize) -> Vec<[f32; 3]> {
        self.rig
            .as_ref()
            .map(|r| r.offsets_at(&self.scene, self.track.time(n)))
            .unwrap_or_default()
    }

    /// Morph-target weights for track frame `n`.
    pub fn weights(&self, n: usize) -> Vec<f32> {
        let alpha = self.track.weights.get(n).map(Vec::as_slice).unwrap_or(&[]);
        compose::frame_weights(
            &self.character,
            &self.face,
            &self.track.shapes,
            alpha,
            &self.scene,
            self.track.time(n),
        )
    }
}

/// `<dir>/<stem>.mapping.json` beside the face, when it exists.
fn default_mapping(face: &Path) -> Option<PathBuf> {
    let stem = face.file_stem()?.to_string_lossy();
    let p = face.with_file_name(format!("{stem}.mapping.json"));
    p.is_file().then_some(p)
}
