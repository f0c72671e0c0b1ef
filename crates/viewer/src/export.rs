//! Export from the UI: the track (JSON/CSV, as `kuchipaku analyze` writes it), the composed
//! target weights per frame (CSV), PNG frames of the face and the face as glTF with its
//! animation. ΔM is in every one that shows the face: target tweaks in the weights, control-point
//! offsets through the control kernel (PNG) or as morph targets of their own (glTF, see
//! `kuchipaku_morph::export`). The weights CSV holds target weights only, so it carries the
//! target tweaks but not the control points.

use crate::control_mode::ControlMode;
use crate::document::Document;
use crate::error::{Result, ViewerError};
use crate::face_view::Orbit;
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

/// Why an export cannot run here.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Unavailable {
    #[error("needs the GPU face renderer (wgpu)")]
    NeedsGpu,
}

/// Whether an export can run here, or why not.
pub fn available(kind: ExportKind, gpu: bool) -> std::result::Result<(), Unavailable> {
    match kind {
        ExportKind::PngFrames if !gpu => Err(Unavailable::NeedsGpu),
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

/// Why an export failed (inside [`ViewerError::Export`], which names the output).
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("the project moves control points, but no rig could be built: {0}")]
    NoRig(String),
    #[error("no track (the audio did not load)")]
    NoTrack,
    #[error("no face loaded")]
    NoFace,
    #[error("no GPU")]
    NoGpu,
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Morph(#[from] kuchipaku_morph::Error),
    #[error(transparent)]
    Image(#[from] image::ImageError),
}

fn err(path: &Path, source: impl Into<ExportError>) -> ViewerError {
    ViewerError::Export {
        path: path.to_path_buf(),
        source: source.into(),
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
    camera: Orbit,
    control: &ControlMode,
) -> Result<String> {
    let scene = &doc.project.scene;
    if !scene.control_tweaks.is_empty()
        && control.rig().is_none()
        && matches!(kind, ExportKind::PngFrames | ExportKind::Gltf)
    {
        return Err(err(
            path,
            ExportError::NoRig(
                control
                    .error
                    .clone()
                    .unwrap_or_else(|| "no face is loaded".into()),
            ),
        ));
    }
    let track = doc
        .track
        .as_ref()
        .ok_or_else(|| err(path, ExportError::NoTrack))?;
    match kind {
        ExportKind::TrackJson => {
            crate::project::write_atomic(path, track.to_json().as_bytes())?;
        }
        ExportKind::TrackCsv => {
            let mut out = Vec::new();
            track.write_csv(&mut out).map_err(|e| err(path, e))?;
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
            let io = |e: std::io::Error| err(path, e);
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
            let rs = render_state.ok_or_else(|| err(path, ExportError::NoGpu))?;
            let n = png_frames(&rs.device, &rs.queue, doc, path, camera, control)?;
            return Ok(format!("Exported {n} frames to {}", path.display()));
        }
        ExportKind::Gltf => {
            let face = doc
                .face
                .as_ref()
                .ok_or_else(|| err(path, ExportError::NoFace))?;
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
            .map_err(|e| err(path, e))?;
        }
    }
    Ok(format!("Exported {}", path.display()))
}

/// Size of exported PNG frames (`kuchipaku render`'s default).
pub const PNG_SIZE: [u32; 2] = [512, 512];

/// Renders every frame of the track to `dir/frame_NNNNN.png` with morph's renderer, as
/// `kuchipaku render` does (same camera for the default orbit, same lights and background);
/// returns the number of frames.
pub fn png_frames(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    doc: &Document,
    dir: &Path,
    camera: Orbit,
    control: &ControlMode,
) -> Result<usize> {
    let track = doc
        .track
        .as_ref()
        .ok_or_else(|| err(dir, ExportError::NoTrack))?;
    let face = doc
        .face
        .as_ref()
        .ok_or_else(|| err(dir, ExportError::NoFace))?;
    let scene = &doc.project.scene;
    let opts = kuchipaku_morph::RenderOptions {
        width: PNG_SIZE[0],
        height: PNG_SIZE[1],
        camera: Some(camera.camera(face)),
        ..Default::default()
    };
    let rig = control.rig().map(|r| &**r);
    let mut renderer = kuchipaku_morph::FrameRenderer::new(device, queue, face, rig, &opts)
        .map_err(|e| err(dir, e))?;
    std::fs::create_dir_all(dir).map_err(|e| ViewerError::io(dir, e))?;
    let names = face.target_names();
    for f in 0..track.len() {
        let t = track.time(f);
        let w = doc.weights_at(t);
        let weights: Vec<f32> = names
            .iter()
            .map(|n| w.get(n).copied().unwrap_or(0.0))
            .collect();
        let offsets = control
            .frame(scene, t)
            .map(|c| c.offsets)
            .unwrap_or_default();
        let img = renderer
            .render(&weights, &offsets)
            .map_err(|e| err(dir, e))?;
        let file = dir.join(format!("frame_{f:05}.png"));
        let mut png = std::io::Cursor::new(Vec::new());
        img.write_to(&mut png, image::ImageFormat::Png)
            .map_err(|e| err(&file, e))?;
        crate::project::write_atomic(&file, png.get_ref())?;
    }
    Ok(track.len())
}
