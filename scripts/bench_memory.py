#!/usr/bin/env python3
"""Peak memory and time of `kuchipaku analyze` and `kuchipaku formants` on 1 and 5 minutes of
speech (the bundled corpus sentences, 16 kHz mono, concatenated): what grows with the file's
length. Prints a table (peak resident set, from GNU time's %M: a child forked from Python would
report Python's own resident set as its peak).

  python3 scripts/bench_memory.py [--bin target/release/kuchipaku] [--runs 3]

Needs a release build (`cargo build --release`) and /usr/bin/time (Debian: `apt install time`).
"""
import argparse, os, statistics, subprocess, sys, tempfile, time

from bench_formants_file import speech  # the same 16 kHz speech, from the corpus sentences


def run(cmd):
    t = time.perf_counter()
    p = subprocess.run(["/usr/bin/time", "-f", "%M", *cmd], stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{p.stderr}")
    return time.perf_counter() - t, int(p.stderr.strip().splitlines()[-1]) / 1024  # KB → MB


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="target/release/kuchipaku")
    ap.add_argument("--runs", type=int, default=3)
    a = ap.parse_args()
    tmp = tempfile.mkdtemp()
    print("| command | audio | peak resident MB | wall s (median) |")
    print("|---|---|---|---|")
    for minutes in (1, 5):
        wav = os.path.join(tmp, f"speech{minutes}.wav")
        dur = speech(wav, 60 * minutes)
        for name, args in (
            ("analyze", ["analyze", wav, "-o", os.path.join(tmp, "t.json")]),
            ("formants", ["formants", wav, "-o", os.path.join(tmp, "f.csv")]),
        ):
            res = [run([a.bin, *args]) for _ in range(a.runs)]
            mb = max(r[1] for r in res)
            wall = statistics.median(r[0] for r in res)
            print(f"| `{name}` | {dur:.0f} s, 16 kHz | {mb:.1f} | {wall:.2f} |")


if __name__ == "__main__":
    sys.exit(main())
