//! Development aid: per-10 ms features of one corpus speaker's sentences with their truth phone,
//! as CSV on stdout (`phone,loud,level,d2,high,post_a..post_o`).
use kuchipaku_analysis::audio::read_audio;
use kuchipaku_analysis::calibration::Calibration;
use kuchipaku_analysis::closure::LevelTracker;
use kuchipaku_analysis::features::{FeatureExtractor, window_len};
use kuchipaku_analysis::vowel::VowelModel;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let corpus =
        PathBuf::from(std::env::var("KUCHIPAKU_SHARED").unwrap_or_else(|_| "/work/shared".into()))
            .join("corpus");
    let spk = std::env::args().nth(1).unwrap_or_else(|| "spk0".into());
    let p: Vec<PathBuf> = ["a", "i", "u", "e", "o"]
        .iter()
        .map(|v| corpus.join(format!("calib/{spk}_vowel_{v}.wav")))
        .collect();
    let cal = Calibration::from_recordings([&p[0], &p[1], &p[2], &p[3], &p[4]])?;
    let model = VowelModel::from_calibration(&cal)?;
    println!("file,t,phone,loud,level,d2,high,pa,pi,pu,pe,po,href");
    let href = cal.min_high_ratio_db();
    for s in 1..=22 {
        let stem = format!("{spk}_s{s:02}");
        let Ok(lab) = std::fs::read_to_string(corpus.join(format!("truth/{stem}.lab"))) else {
            continue;
        };
        let a = read_audio(&corpus.join(format!("wav/{stem}.wav")))?.resampled(16000)?;
        let segs: Vec<(f64, f64, String)> = lab
            .lines()
            .filter_map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                Some((
                    f.first()?.parse().ok()?,
                    f.get(1)?.parse().ok()?,
                    (*f.get(2)?).to_string(),
                ))
            })
            .collect();
        let mut ex = FeatureExtractor::new();
        let mut lev = LevelTracker::new(Some(cal.level_db), 8.0, 0.01);
        let n = window_len();
        let mut buf = vec![0f32; n];
        let mut i = 0usize;
        loop {
            let t = (i as f64 + 0.5) * 0.01;
            if t > a.duration_s() {
                break;
            }
            let c = (t * 16000.0).round() as isize - (n / 2) as isize;
            for (j, b) in buf.iter_mut().enumerate() {
                let k = c + j as isize;
                *b = if k >= 0 && (k as usize) < a.samples.len() {
                    a.samples[k as usize]
                } else {
                    0.0
                };
            }
            let f = ex.features(&buf);
            let sc = model.scores(&f.mfcc);
            let level = lev.update(f.loudness_db);
            let ph = segs
                .iter()
                .find(|s| t >= s.0 + 0.2 * (s.1 - s.0) && t <= s.1 - 0.2 * (s.1 - s.0))
                .map_or("-", |s| s.2.as_str());
            let pp = sc.posterior;
            println!(
                "{stem},{t:.3},{ph},{:.1},{level:.1},{:.2},{:.1},{:.2},{:.2},{:.2},{:.2},{:.2},{href:.1}",
                f.loudness_db, sc.nearest_d2, f.high_ratio_db, pp[0], pp[1], pp[2], pp[3], pp[4]
            );
            i += 1;
        }
    }
    Ok(())
}
