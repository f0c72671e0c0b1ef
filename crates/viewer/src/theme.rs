//! Every colour the viewer draws with, named by what it shows. The panels take theirs from here,
//! so a palette change (or a light theme) is one file.

use egui::Color32;

const fn rgb(r: u8, g: u8, b: u8) -> Color32 {
    Color32::from_rgb(r, g, b)
}

const fn gray(v: u8) -> Color32 {
    Color32::from_gray(v)
}

// --- Messages ---------------------------------------------------------------------------------
/// An error in the status bar, the inspector or a panel.
pub const ERROR: Color32 = rgb(255, 130, 110);
/// A warning (and the silent clock).
pub const WARNING: Color32 = rgb(230, 190, 90);
/// "* unsaved".
pub const UNSAVED: Color32 = rgb(255, 200, 80);

// --- Live take --------------------------------------------------------------------------------
/// The Live toggle while a take runs.
pub const LIVE: Color32 = rgb(255, 110, 100);
pub const METER_BACK: Color32 = gray(40);
/// Level meter near full scale, loud, and in the speech range.
pub const METER_CLIP: Color32 = rgb(235, 80, 70);
pub const METER_LOUD: Color32 = WARNING;
pub const METER_OK: Color32 = rgb(110, 200, 120);
pub const METER_PEAK: Color32 = gray(230);

// --- Timeline ---------------------------------------------------------------------------------
/// The mouth shapes, in track column order (a i u e o m_b_p).
pub const SHAPES: [Color32; 6] = [
    rgb(230, 90, 80),
    rgb(90, 170, 240),
    rgb(120, 200, 120),
    rgb(230, 190, 70),
    rgb(190, 120, 230),
    rgb(160, 160, 160),
];
pub const LANE_HEADER: Color32 = gray(40);
pub const LANE_HEADER_ACTIVE: Color32 = rgb(60, 70, 95);
pub const LANE_TEXT: Color32 = gray(230);
pub const LANE_VALUE: Color32 = gray(170);
pub const LANE_NOTE: Color32 = gray(160);
pub const HEADER_TEXT: Color32 = gray(220);
pub const LOOP_RANGE: Color32 = Color32::from_rgba_unmultiplied_const(90, 160, 255, 70);
pub const PLAYHEAD: Color32 = rgb(255, 80, 60);
pub const WAVEFORM: Color32 = rgb(110, 190, 150);
/// F1, F2, F3 dots on the spectrogram.
pub const FORMANTS: [Color32; 3] = [rgb(255, 60, 60), rgb(255, 170, 40), rgb(250, 250, 120)];
/// Value grid of a curve lane: the 1.0 line and the others.
pub const GRID_ONE: Color32 = gray(55);
pub const GRID: Color32 = gray(45);
pub const GAMMA: Color32 = rgb(255, 170, 60);
pub const EMOTION: Color32 = rgb(120, 200, 255);
pub const TARGET_TWEAK: Color32 = rgb(200, 140, 255);
pub const BOX_SELECT_FILL: Color32 = Color32::from_rgba_unmultiplied_const(120, 160, 255, 40);
pub const BOX_SELECT_STROKE: Color32 = rgb(120, 160, 255);
pub const KEY: Color32 = gray(235);
pub const KEY_SELECTED: Color32 = rgb(255, 220, 60);
/// Phone lane: lip closures, silences and other consonants (vowels take their shape's colour).
pub const PHONE_CLOSURE: Color32 = rgb(200, 200, 200);
pub const PHONE_SILENCE: Color32 = gray(60);
pub const PHONE_OTHER: Color32 = gray(120);
pub const RULER_BACK: Color32 = gray(45);
pub const RULER_TICK: Color32 = gray(90);
pub const RULER_TEXT: Color32 = gray(200);
pub const RULER_FRAME_TICK: Color32 = gray(140);

// --- Face view --------------------------------------------------------------------------------
pub const FACE_BACK: Color32 = rgb(23, 25, 31);
pub const FACE_ERROR: Color32 = rgb(255, 120, 100);
pub const FACE_TEXT: Color32 = gray(210);
pub const FACE_TEXT_DIM: Color32 = gray(170);
pub const HANDLE: Color32 = rgb(90, 200, 255);
pub const HANDLE_ACTIVE: Color32 = rgb(255, 210, 90);
pub const HANDLE_OUTLINE: Color32 = gray(20);
/// The 2D sketch of a face drawn when there is no GPU or no face.
pub const SKETCH_SKIN: Color32 = rgb(200, 160, 140);
pub const SKETCH_DARK: Color32 = rgb(60, 30, 30);
pub const SKETCH_OUTLINE: Color32 = rgb(150, 110, 95);
pub const SKETCH_EYE: Color32 = rgb(70, 50, 40);
pub const SKETCH_BROW: Color32 = rgb(90, 60, 45);
pub const SKETCH_LIPS: Color32 = rgb(170, 80, 80);
pub const SKETCH_MOUTH: Color32 = rgb(80, 20, 25);
pub const SKETCH_LABEL: Color32 = gray(140);
