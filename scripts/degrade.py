#!/usr/bin/env python3
"""Copies of a folder's WAVs as a worse microphone or room would give them, to see how a track
holds up: background noise at a signal-to-noise ratio, room reverberation (an exponentially
decaying noise tail after the direct sound), or a quieter level. Deterministic (fixed seed);
16-bit PCM out, the input's rate, mono (channels averaged). Labels and transcripts beside the
WAVs are not copied: score the copies against the originals' labels.

  python3 scripts/degrade.py IN_DIR OUT_DIR [--snr DB] [--reverb-ms TAU --drr DB] [--peak-dbfs DB]

  --snr 20          noise 20 dB below the speech's mean power (white noise smoothed over four
                    samples, so a little less hiss than white)
  --reverb-ms 50    a tail decaying with time constant 50 ms (RT60 about 6.9 x that: 0.35 s,
                    a furnished room) ...
  --drr 10          ... 10 dB below the direct sound in energy (a close microphone; 0 dB is
                    a far one)
  --peak-dbfs -40   the result scaled to peak at -40 dBFS (then re-quantised to 16 bits)

Then e.g. `cargo run --release -p kuchipaku-analysis --example eval_lipsync -- OUT_DIR PRED loop`
and `python3 ../shared/tools/score_lipsync.py --truth-dir LABELS --pred-dir PRED --fps 100`.
Needs numpy.
"""
import argparse, glob, os, sys, wave

import numpy as np


def read(path):
    w = wave.open(path)
    if w.getsampwidth() != 2:
        sys.exit(f"{path}: only 16-bit PCM WAV is read here")
    x = np.frombuffer(w.readframes(w.getnframes()), dtype="<i2").astype(np.float64) / 32768.0
    ch = w.getnchannels()
    if ch > 1:
        x = x[: len(x) // ch * ch].reshape(-1, ch).mean(1)
    return x, w.getframerate()


def write(path, x, rate):
    y = np.clip(np.round(x * 32767.0), -32768, 32767).astype("<i2")
    tmp = path + ".tmp"
    with wave.open(tmp, "wb") as w:
        w.setnchannels(1), w.setsampwidth(2), w.setframerate(rate)
        w.writeframes(y.tobytes())
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("in_dir")
    ap.add_argument("out_dir")
    ap.add_argument("--snr", type=float)
    ap.add_argument("--reverb-ms", type=float)
    ap.add_argument("--drr", type=float, default=10.0)
    ap.add_argument("--peak-dbfs", type=float)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    files = sorted(glob.glob(os.path.join(a.in_dir, "*.wav")))
    if not files:
        sys.exit(f"{a.in_dir}: no .wav files")
    os.makedirs(a.out_dir, exist_ok=True)
    rng = np.random.default_rng(a.seed)
    for f in files:
        x, rate = read(f)
        peak_in = np.abs(x).max()
        if a.reverb_ms:
            t = np.arange(int(8 * a.reverb_ms / 1000 * rate)) / rate
            tail = rng.standard_normal(len(t)) * np.exp(-t / (a.reverb_ms / 1000))
            tail[0] = 0.0
            tail *= np.sqrt(10 ** (-a.drr / 10) / max(np.sum(tail**2), 1e-30))
            tail[0] = 1.0  # the direct sound
            x = np.convolve(x, tail)[: len(x)]
            x *= peak_in / max(np.abs(x).max(), 1e-12)
        if a.snr is not None:
            n = np.convolve(rng.standard_normal(len(x)), np.ones(4) / 4, "same")
            p = np.mean(x**2)
            x = x + n * np.sqrt(p / 10 ** (a.snr / 10) / max(np.mean(n**2), 1e-30))
        if a.peak_dbfs is not None:
            x = x * 10 ** (a.peak_dbfs / 20) / max(np.abs(x).max(), 1e-12)
        write(os.path.join(a.out_dir, os.path.basename(f)), x, rate)
    print(f"{len(files)} files -> {a.out_dir}")


if __name__ == "__main__":
    main()
