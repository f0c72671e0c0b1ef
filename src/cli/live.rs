//! `kuchipaku live`: a microphone (or a file played as if live) → weights per frame, as JSON
//! lines on stdout and/or the VMC protocol to a VTuber app.

use super::CliError;
use kuchipaku::analysis::acoustic::AcousticOptions;
use kuchipaku::analysis::calibration::Calibration;
use kuchipaku::audio::{CaptureConfig, LIBRARY};
use kuchipaku::live::{
    self, DeviceSource, FileSource, JsonLines, LiveAnalyzer, LiveError, Pace, Sink, Source,
    VmcMapping, VmcSender,
};
use std::path::PathBuf;

/// Drive a face live: weights per animation frame from the microphone, as soon as each is final.
#[derive(Debug, clap::Args)]
#[command(after_help = "Examples:\n  \
kuchipaku live                                   # default microphone → JSON lines on stdout\n  \
kuchipaku live --vmc 127.0.0.1:39539             # → VSeeFace / VMagicMirror / Warudo (VRM 1 names)\n  \
kuchipaku live --device hw:1,0 --vmc 127.0.0.1:39539 --vmc-names vrm0\n  \
kuchipaku live --input line.wav --fast > line.jsonl   # a file as if live, as fast as it goes\n\n\
Each line is {\"frame\",\"time\",\"a\",\"i\",\"u\",\"e\",\"o\",\"m_b_p\",\"loudness_db\"}. VMC sends\n\
/VMC/Ext/Blend/Val <name> <value> per shape, then /VMC/Ext/Blend/Apply, each frame. The analysis is\n\
the streaming one: the same numbers as `kuchipaku analyze FILE --no-phone-loop --lead-ms 0\n\
--keep-level` (the acoustic model's phone loop is offline only). Stops at the end of --input, after\n\
--seconds, or on Ctrl+C.")]
pub struct Args {
    /// Feed this audio file as if it were captured live, instead of a microphone.
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// With --input: as fast as possible instead of at real time.
    #[arg(long, requires = "input")]
    pub fast: bool,
    /// ALSA capture device (`default`, `hw:1,0`, `plughw:1`, …).
    #[arg(long, default_value = "default", conflicts_with = "input")]
    pub device: String,
    /// Ask the device for this rate (Hz) and stop if it refuses; default: the first of 16000
    /// (the analysis rate: the sound server converts), 48000, 44100, 32000, 96000, 8000 that it
    /// takes. At 48000 kuchipaku resamples itself (a sharper filter, about 10 ms later).
    #[arg(long, conflicts_with = "input")]
    pub rate: Option<u32>,
    /// Ask the device for this many channels (they are averaged); default: mono, else what it has.
    #[arg(long, conflicts_with = "input")]
    pub channels: Option<usize>,
    /// Block length in milliseconds: how much audio is handed over at once.
    #[arg(long, default_value_t = 10.0)]
    pub buffer_ms: f64,
    /// Animation frames per second (100: the lowest latency; at 60 the mouth follows about
    /// 10 ms later, see the README).
    #[arg(long, default_value_t = 100.0)]
    pub fps: f64,
    /// Speaker calibration from `kuchipaku calibrate`.
    #[arg(long)]
    pub calibration: Option<PathBuf>,
    /// Send the weights to this VMC receiver (`HOST:PORT`; VSeeFace and VMagicMirror listen on
    /// 39539 by default).
    #[arg(long, value_name = "HOST:PORT")]
    pub vmc: Option<String>,
    /// Expression names sent over VMC: VRM 1 (`aa ih ou ee oh`) or VRM 0 (`A I U E O`).
    #[arg(long, value_parser = ["vrm1", "vrm0"], default_value = "vrm1")]
    pub vmc_names: String,
    /// A JSON file mapping kuchipaku's shapes to the receiver's names, instead of --vmc-names,
    /// e.g. {"a":"aa","i":"ih","u":"ou","e":"ee","o":"oh","m_b_p":"mouthClose"}.
    #[arg(long, conflicts_with = "vmc_names")]
    pub vmc_map: Option<PathBuf>,
    /// Local address to send VMC from (`ADDR:PORT`); default: any free port.
    #[arg(long, value_name = "ADDR:PORT", requires = "vmc")]
    pub vmc_bind: Option<String>,
    /// Also print JSON lines on stdout when sending VMC (they are printed by default otherwise).
    #[arg(long)]
    pub json: bool,
    /// Stop after this many seconds of input.
    #[arg(long)]
    pub seconds: Option<f64>,
}

pub fn run(args: Args) -> Result<(), CliError> {
    if !(args.fps.is_finite() && args.fps >= 1.0 && args.fps <= 1000.0) {
        return Err(CliError::Usage(format!(
            "--fps {} is out of range (1 to 1000)",
            args.fps
        )));
    }
    if !(args.buffer_ms.is_finite() && (1.0..=1000.0).contains(&args.buffer_ms)) {
        return Err(CliError::Usage(format!(
            "--buffer-ms {} is out of range (1 to 1000)",
            args.buffer_ms
        )));
    }
    if let Some(s) = args.seconds
        && !(s.is_finite() && s > 0.0)
    {
        return Err(CliError::Usage(format!("--seconds {s} must be above 0")));
    }
    if args.rate.is_some_and(|r| !(4000..=768_000).contains(&r)) {
        return Err(CliError::Usage(format!(
            "--rate {} is out of range (4000 to 768000 Hz)",
            args.rate.unwrap_or_default()
        )));
    }
    if args.channels.is_some_and(|c| !(1..=64).contains(&c)) {
        return Err(CliError::Usage("--channels must be 1 to 64".into()));
    }
    let calibration = args
        .calibration
        .as_deref()
        .map(Calibration::load)
        .transpose()?;
    // The receiver and the output first, so a bad target fails before the microphone opens.
    let mut vmc = match &args.vmc {
        None => None,
        Some(target) => {
            let mapping = match &args.vmc_map {
                Some(p) => VmcMapping::load(p)?,
                None if args.vmc_names == "vrm0" => VmcMapping::vrm0(),
                None => VmcMapping::vrm1(),
            };
            Some(VmcSender::connect(
                target,
                args.vmc_bind.as_deref(),
                mapping,
            )?)
        }
    };
    let mut json = (args.json || vmc.is_none()).then(|| JsonLines::new(std::io::stdout().lock()));
    let block_s = args.buffer_ms / 1000.0;
    let mut source: Box<dyn Source> = match &args.input {
        Some(path) => Box::new(FileSource::open(
            path,
            block_s,
            if args.fast {
                Pace::Fast
            } else {
                Pace::RealTime
            },
        )?),
        None => Box::new(DeviceSource::open(
            LIBRARY,
            &CaptureConfig {
                device: args.device.clone(),
                rate: args.rate,
                channels: args.channels,
                block_s,
            },
        )?),
    };
    let opts = AcousticOptions {
        fps: args.fps,
        calibration,
        ..AcousticOptions::default()
    };
    let analyzer = LiveAnalyzer::new(source.rate(), source.channels(), opts)?;
    log::info!(
        "live: {} Hz, {} channel(s), {:.0} ms blocks, {} fps; analysis latency {:.1} ms from a \
         frame's centre",
        source.rate(),
        source.channels(),
        args.buffer_ms,
        args.fps,
        analyzer.latency_s() * 1000.0
    );
    let mut sinks: Vec<&mut dyn Sink> = Vec::new();
    if let Some(j) = json.as_mut() {
        sinks.push(j);
    }
    if let Some(v) = vmc.as_mut() {
        sinks.push(v);
    }
    let stats = match live::run(source.as_mut(), analyzer, &mut sinks, args.seconds) {
        // The reader of the JSON lines went away (`kuchipaku live | head`): a normal end.
        Err(LiveError::Output(e)) if e.kind() == std::io::ErrorKind::BrokenPipe => return Ok(()),
        r => r?,
    };
    log::info!(
        "live: {} frames from {:.2} s of input",
        stats.frames,
        stats.seconds
    );
    Ok(())
}
