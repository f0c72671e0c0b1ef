//! Export from the UI: the track (JSON/CSV, as `kuchipaku analyze` writes it), the composed
//! target weights per frame (CSV), PNG frames of the face and the face as glTF with its
//! animation. ΔM is in every one that shows the face: target tweaks in the weights, control-point
//! offsets through the control kernel (PNG) or as morph targets of their own (glTF, see
//! `kuchipaku_morph::export`). The weights CSV holds target weights only, so it carries the
//! target tweaks but not the control points.

use crate::control_mode::ControlMode;
use crate::document::Document;
use crate::error::{Result, ViewerError};
use crate::face_render::{self, Camera};
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportKind {
    TrackJson,
    TrackCsv,
    WeightsCsv,
    PngFrames,
    Gltf,
}

impl ExportKind {
    pub const ALL: [ExportKind; 5] = [
        ExportKind::TrackJson,
        ExportKind::TrackCsv,
        ExportKind::WeightsCsv,
        ExportKind::PngFrames,
        ExportKind::Gltf,
    ];

    pub fn label(self) -> &'static str {
        match self {
            ExportKind::TrackJson => "Track JSON…",
            ExportKind::TrackCsv => "Track CSV…",
            ExportKind::WeightsCsv => "Target weights CSV (with γ, β, ΔM)…",
            ExportKind::PngFrames => "PNG frames…",
            ExportKind::Gltf => "glTF with animation…",
        }
    }

    pub fn help(self) -> &'static str {
        match self {
            ExportKind::TrackJson => {
                "The analysed mouth-shape weights α per frame (kuchipaku track JSON)."
            }
            ExportKind::TrackCsv => "frame,time,a,i,u,e,o,m_b_p — α per frame.",
            ExportKind::WeightsCsv => {
                "frame,time,<target…> — the face's morph-target weights per frame after γ, β and ΔM: what the game plays."
            }
            ExportKind::PngFrames => {
                "One PNG per frame of the face view (a folder; created if needed)."
            }
            ExportKind::Gltf => {
                "The face (.glb or .gltf) with one LINEAR weights animation sampled at every frame, after γ, β and ΔM; control-point tweaks become morph targets of their own (the morph crate's exporter, as `kuchipaku export`)."
            }
        }
    }
}

/// Whether an export can run here, or why not.
pub fn available(kind: ExportKind, gpu: bool) -> std::result::Result<(), String> {
    match kind {
        ExportKind::PngFrames if !gpu => Err("needs the GPU face renderer (wgpu)".into()),
        _ => Ok(()),
    }
}

/// A default output path beside the project.
pub fn default_path(kind: ExportKind, project: &Path) -> PathBuf {
    let name = project
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("untitled")
        .trim_end_matches(crate::project::PROJECT_EXTENSION)
        .to_string();
    let file = match kind {
        ExportKind::TrackJson => format!("{name}.track.json"),
        ExportKind::TrackCsv => format!("{name}.track.csv"),
        ExportKind::WeightsCsv => format!("{name}.weights.csv"),
        ExportKind::PngFrames => format!("{name}_frames"),
        ExportKind::Gltf => format!("{name}.glb"),
    };
    project.with_file_name(file)
}

fn err(path: &Path, message: impl Into<String>) -> ViewerError {
    ViewerError::Export {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Runs an export. `control` is the viewer's control-point mode, whose rig carries the
/// project's control tweaks (build it with [`ControlMode::ensure`] first). Returns a line for
/// the status bar.
pub fn run(
    kind: ExportKind,
    doc: &Document,
    path: &Path,
    render_state: Option<&egui_wgpu::RenderState>,
    camera: Camera,
    control: &ControlMode,
) -> Result<String> {
    let scene = &doc.project.scene;
    if !scene.control_tweaks.is_empty()
        && control.rig().is_none()
        && matches!(kind, ExportKind::PngFrames | ExportKind::Gltf)
    {
        return Err(err(
            path,
            format!(
                "the project moves control points, but no rig could be built: {}",
                control.error.as_deref().unwrap_or("no face is loaded")
            ),
        ));
    }
    let track = doc
        .track
        .as_ref()
        .ok_or_else(|| err(path, "no track (the audio did not load)"))?;
    match kind {
        ExportKind::TrackJson => {
            crate::project::write_atomic(path, track.to_json().as_bytes())?;
        }
        ExportKind::TrackCsv => {
            let mut out = Vec::new();
            track
                .write_csv(&mut out)
                .map_err(|e| err(path, e.to_string()))?;
            crate::project::write_atomic(path, &out)?;
        }
        ExportKind::WeightsCsv => {
            let names: Vec<String> = match &doc.face {
                Some(f) => f.target_names().to_vec(),
                None => {
                    let mut all = std::collections::BTreeSet::new();
                    for n in 0..track.len() {
                        all.extend(doc.weights_at(track.time(n)).into_keys());
                    }
                    all.into_iter().collect()
                }
            };
            let mut out = Vec::new();
            let io = |e: std::io::Error| err(path, e.to_string());
            write!(out, "frame,time").map_err(io)?;
            for n in &names {
                write!(out, ",{n}").map_err(io)?;
            }
            writeln!(out).map_err(io)?;
            for f in 0..track.len() {
                let t = track.time(f);
                let w = doc.weights_at(t);
                write!(out, "{f},{t:.6}").map_err(io)?;
                for n in &names {
                    write!(out, ",{:.4}", w.get(n).copied().unwrap_or(0.0)).map_err(io)?;
                }
                writeln!(out).map_err(io)?;
            }
            crate::project::write_atomic(path, &out)?;
        }
        ExportKind::PngFrames => {
            let rs = render_state.ok_or_else(|| err(path, "no GPU"))?;
            let face = doc
                .face
                .as_ref()
                .ok_or_else(|| err(path, "no face loaded"))?;
            std::fs::create_dir_all(path).map_err(|e| ViewerError::io(path, e))?;
            let names = face.target_names().to_vec();
            let frames = (0..track.len()).map(|f| {
                let t = track.time(f);
                let w = doc.weights_at(t);
                let weights = names
                    .iter()
                    .map(|n| w.get(n).copied().unwrap_or(0.0))
                    .collect::<Vec<f32>>();
                (weights, control.frame(scene, t))
            });
            let size = [512u32, 512];
            let n = face_render::render_frames(
                rs,
                face,
                doc.face_generation,
                frames,
                camera,
                size,
                |i, rgba| {
                    let file = path.join(format!("frame_{i:05}.png"));
                    let img = image::RgbaImage::from_raw(size[0], size[1], rgba)
                        .ok_or("bad image size")?;
                    img.save(&file)
                        .map_err(|e| format!("{}: {e}", file.display()))
                },
            )
            .map_err(|e| err(path, e))?;
            return Ok(format!("Exported {n} frames to {}", path.display()));
        }
        ExportKind::Gltf => {
            let face = doc
                .face
                .as_ref()
                .ok_or_else(|| err(path, "no face loaded"))?;
            let names = face.target_names().to_vec();
            let frames: Vec<Vec<f32>> = (0..track.len())
                .map(|f| {
                    let w = doc.weights_at(track.time(f));
                    names
                        .iter()
                        .map(|n| w.get(n).copied().unwrap_or(0.0))
                        .collect()
                })
                .collect();
            let rig = control.rig().filter(|_| !scene.control_tweaks.is_empty());
            let offsets: Vec<Vec<[f32; 3]>> = match rig {
                Some(r) => (0..track.len())
                    .map(|f| r.offsets_at(scene, track.time(f)))
                    .collect(),
                None => Vec::new(),
            };
            let control = rig.map(|r| kuchipaku_morph::ControlFrames {
                rig: r,
                offsets: &offsets,
            });
            kuchipaku_morph::write_animated_gltf_controlled(
                &face.path, path, track.fps, &frames, None, control,
            )
            .map_err(|e| err(path, e.to_string()))?;
        }
    }
    Ok(format!("Exported {}", path.display()))
}
