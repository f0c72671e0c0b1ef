#!/usr/bin/env python3
"""File to file: `kuchipaku formants` (a process: start-up, read, analysis, atomic CSV write)
against Praat through parselmouth (read the WAV, To Formant (burg), save; Python's own start-up
not counted), on the same WAV, pinned to one core, interleaved runs. Prints a table.

  python3 scripts/bench_formants_file.py [WAV] [--bin target/release/kuchipaku] [--runs 15]

Without WAV, 60 s made from the bundled corpus sentences (tests/corpus/wav). Needs
`pip install praat-parselmouth` and a release build (`cargo build --release`).
"""
import argparse, glob, os, statistics, subprocess, sys, tempfile, time, wave


def speech(path, seconds=60):
    """At least `seconds` of the bundled corpus sentences (16 kHz mono) into a WAV at `path`;
    returns its length in seconds. `scripts/bench_memory.py` uses it too."""
    files = sorted(glob.glob(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "corpus", "wav", "spk*_s*.wav")))
    out = wave.open(path, "wb")
    out.setnchannels(1), out.setsampwidth(2), out.setframerate(16000)
    n = 0
    while n < seconds * 16000:
        for f in files:
            w = wave.open(f)
            if w.getframerate() != 16000 or w.getnchannels() != 1:
                continue
            out.writeframes(w.readframes(w.getnframes()))
            n += w.getnframes()
            if n >= seconds * 16000:
                break
    out.close()
    return n / 16000


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("wav", nargs="?")
    ap.add_argument("--bin", default="target/release/kuchipaku")
    ap.add_argument("--runs", type=int, default=15)
    a = ap.parse_args()
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    except (AttributeError, OSError):
        pass
    import parselmouth
    tmp = tempfile.mkdtemp()
    wav = a.wav or os.path.join(tmp, "speech60.wav")
    dur = speech(wav) if not a.wav else wave.open(wav).getnframes() / wave.open(wav).getframerate()
    ours, praat, ours_cpu, praat_cpu = [], [], [], []
    for _ in range(a.runs):
        t = time.perf_counter()
        p = subprocess.Popen([a.bin, "formants", wav, "--step-ms", "10", "-o", os.path.join(tmp, "k.csv")])
        _, status, ru = os.wait4(p.pid, 0)
        ours.append(time.perf_counter() - t)
        if status != 0:
            sys.exit(f"{a.bin} formants failed")
        ours_cpu.append(ru.ru_utime + ru.ru_stime)
        t = time.perf_counter()
        c = time.process_time()
        s = parselmouth.Sound(wav)
        f = s.to_formant_burg(time_step=0.01, max_number_of_formants=5, maximum_formant=5500,
                              window_length=0.025, pre_emphasis_from=50)
        f.save(os.path.join(tmp, "p.Formant"), parselmouth.Data.FileFormat.SHORT_TEXT)
        praat.append(time.perf_counter() - t)
        praat_cpu.append(time.process_time() - c)
    med = lambda v: statistics.median(v) * 1000
    print(f"{dur:.1f} s of speech, {a.runs} interleaved runs each, one core")
    print("| file to file | wall min ms | wall median ms | CPU median ms |")
    print("|---|---|---|---|")
    print(f"| kuchipaku formants | {min(ours)*1000:.1f} | {med(ours):.1f} | {med(ours_cpu):.1f} |")
    print(f"| Praat (parselmouth) read + To Formant (burg) + save | {min(praat)*1000:.1f} | {med(praat):.1f} | {med(praat_cpu):.1f} |")
    print(f"| Praat / kuchipaku | {min(praat)/min(ours):.1f}x | {statistics.median(praat)/statistics.median(ours):.1f}x | {statistics.median(praat_cpu)/statistics.median(ours_cpu):.1f}x |")


if __name__ == "__main__":
    sys.exit(main())
