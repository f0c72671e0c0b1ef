//! Regenerates `src/calibration/default_speaker.json` from `assets/sample/calib/spk1_vowel_*.wav`.
use kuchipaku_analysis::calibration::Calibration;
use std::path::{Path, PathBuf};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("../../assets/sample/calib");
    let p: Vec<PathBuf> = ["a", "i", "u", "e", "o"]
        .iter()
        .map(|v| dir.join(format!("spk1_vowel_{v}.wav")))
        .collect();
    let mut cal = Calibration::from_recordings([&p[0], &p[1], &p[2], &p[3], &p[4]])?;
    for v in &mut cal.vowels {
        v.source = format!("assets/sample/calib/spk1_vowel_{}.wav", v.vowel);
    }
    cal.save(&root.join("src/calibration/default_speaker.json"))?;
    println!("{}", serde_json::to_string_pretty(&cal)?);
    Ok(())
}
