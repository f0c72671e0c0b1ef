//! `kuchipaku render`: headless renders of the posed face, GPU (lavapipe in CI) or CPU twin.

use super::CliError;
use super::face::FaceArgs;
use kuchipaku::morph::Camera;
use kuchipaku::morph::render::{ControlFrames, RenderOptions, render_frames_controlled};
use kuchipaku::output::write_atomic;
use std::path::PathBuf;

/// Render frames of the face speaking to PNG.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
kuchipaku render --face assets/face/ict_face_arkit.glb --track line.json --frame 40 -o f.png\n  \
kuchipaku render --face assets/face/ict_face_arkit.glb --track line.json --frames 0..90 -o frames/\n  \
kuchipaku render --face assets/face/ict_face_arkit.glb --track line.json --frames 0..90 --every 10 -o sheet.png\n\n\
Frames are animation frames of the track (0-based; A..B excludes B). Needs a Vulkan or GL adapter:\n\
on a machine without a GPU install Mesa's lavapipe (Debian: apt-get install mesa-vulkan-drivers).")]
pub struct Args {
    #[command(flatten)]
    pub face: FaceArgs,
    /// One frame to render.
    #[arg(long, conflicts_with = "frames", required_unless_present = "frames")]
    pub frame: Option<usize>,
    /// A range of frames `A..B` (B excluded): into a folder as `frame_NNNNN.png`, or, when the
    /// output ends in `.png`, one contact sheet of them in rows of `--columns`.
    #[arg(long)]
    pub frames: Option<String>,
    /// With `--frames`, render every Nth frame of the range.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub every: u32,
    /// Frames per row of a contact sheet.
    #[arg(long, default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub columns: u32,
    /// Image size `WxH`.
    #[arg(long, default_value = "512x512")]
    pub size: String,
    /// Camera zoom (1 frames the whole face; 3 is a close-up).
    #[arg(long, default_value_t = 1.0)]
    pub zoom: f32,
    /// What the camera centres on.
    #[arg(long, value_parser = ["face", "mouth"], default_value = "face")]
    pub focus: String,
    /// Blend on the CPU reference path instead of the GPU compute shader.
    #[arg(long)]
    pub cpu: bool,
    /// Output PNG (one frame) or folder (a range).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

pub fn run(args: Args) -> Result<(), CliError> {
    let (w, h) = parse_size(&args.size)?;
    let posed = args.face.load()?;
    let frames: Vec<usize> = match (&args.frame, &args.frames) {
        (Some(n), _) => vec![*n],
        (None, Some(r)) => parse_range(r)?.step_by(args.every as usize).collect(),
        (None, None) => return Err(CliError::Usage("give --frame N or --frames A..B".into())),
    };
    if let Some(&bad) = frames.iter().find(|&&n| n >= posed.track.len()) {
        return Err(CliError::Usage(format!(
            "{}: frame {bad} is past the track's last frame {}",
            args.face.track.display(),
            posed.track.len().saturating_sub(1)
        )));
    }
    let weights: Vec<Vec<f32>> = frames.iter().map(|&n| posed.weights(n)).collect();
    if !(args.zoom.is_finite() && (0.1..=50.0).contains(&args.zoom)) {
        return Err(CliError::Usage(format!(
            "--zoom {} is out of range (0.1 to 50)",
            args.zoom
        )));
    }
    let camera = (args.focus == "mouth")
        .then(|| posed.mouth_bounds())
        .flatten()
        .map(|mouth| Camera::front_at(&posed.face.bounds, mouth.center(), args.zoom));
    let opts = RenderOptions {
        width: w,
        height: h,
        use_cpu: args.cpu,
        zoom: args.zoom,
        camera,
    };
    let offsets: Vec<Vec<[f32; 3]>> = match &posed.rig {
        Some(_) => frames.iter().map(|&n| posed.control_offsets(n)).collect(),
        None => Vec::new(),
    };
    let control = posed.rig.as_ref().map(|rig| ControlFrames {
        rig,
        offsets: &offsets,
    });
    let ctx = kuchipaku::morph::Context::headless()?;
    let images = render_frames_controlled(&ctx, &posed.face, &weights, control, &opts)?;
    if args.frame.is_some() {
        let img = &images[0];
        return save_png(img, &args.output);
    }
    let is_png = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png {
        return save_png(&contact_sheet(&images, args.columns), &args.output);
    }
    std::fs::create_dir_all(&args.output).map_err(CliError::io(&args.output))?;
    for (img, n) in images.iter().zip(&frames) {
        save_png(img, &args.output.join(format!("frame_{n:05}.png")))?;
    }
    Ok(())
}

fn save_png(img: &image::RgbaImage, out: &std::path::Path) -> Result<(), CliError> {
    write_atomic(out, |w| {
        let mut buf = std::io::Cursor::new(Vec::new());
        img.write_to(&mut buf, image::ImageFormat::Png)
            .map_err(std::io::Error::other)?;
        w.write_all(buf.get_ref())
    })
    .map_err(CliError::io(out))
}

/// Tiles equally sized frames left to right, top to bottom.
fn contact_sheet(images: &[image::RgbaImage], columns: u32) -> image::RgbaImage {
    let (w, h) = images.first().map_or((1, 1), image::RgbaImage::dimensions);
    let cols = columns.min(images.len().max(1) as u32);
    let rows = (images.len() as u32).div_ceil(cols).max(1);
    let mut sheet = image::RgbaImage::new(w * cols, h * rows);
    for (i, img) in images.iter().enumerate() {
        let (c, r) = (i as u32 % cols, i as u32 / cols);
        image::imageops::replace(&mut sheet, img, i64::from(c * w), i64::from(r * h));
    }
    sheet
}

fn parse_size(s: &str) -> Result<(u32, u32), CliError> {
    let bad = || {
        CliError::Usage(format!(
            "--size {s}: expected WxH, e.g. 512x512 (16 to 8192)"
        ))
    };
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

fn parse_range(s: &str) -> Result<std::ops::Range<usize>, CliError> {
    let bad = || {
        CliError::Usage(format!(
            "--frames {s}: expected A..B with A < B, e.g. 0..90"
        ))
    };
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    let a: usize = a.trim().parse().map_err(|_| bad())?;
    let b: usize = b.trim().parse().map_err(|_| bad())?;
    if a >= b {
        return Err(bad());
    }
    Ok(a..b)
}
