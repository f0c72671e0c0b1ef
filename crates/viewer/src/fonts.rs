//! The Japanese font: egui's own fonts have no kana, and a transcript is kana. A subset of Noto
//! Sans CJK JP (`fonts/`, SIL Open Font License) is embedded and used after egui's fonts, for
//! the characters they lack.

use egui::{FontData, FontFamily, FontInsert, FontPriority, InsertFontFamily};

const NAME: &str = "Noto Sans CJK JP (subset)";
const DATA: &[u8] = include_bytes!("../fonts/NotoSansCJKjp-Regular-subset.otf");

/// Adds the Japanese font to `ctx` (cheap once it is there: call it at the start of a frame,
/// before any text, and it applies to that frame already).
pub fn install(ctx: &egui::Context) {
    let families = [FontFamily::Proportional, FontFamily::Monospace]
        .into_iter()
        .map(|family| InsertFontFamily {
            family,
            priority: FontPriority::Lowest,
        })
        .collect();
    ctx.add_font(FontInsert::new(NAME, FontData::from_static(DATA), families));
}
