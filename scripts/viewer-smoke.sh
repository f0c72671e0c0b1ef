#!/usr/bin/env bash
# Viewer smoke test: runs the real viewer under Xvfb at 1280x720 on the bundled sample for
# $SECONDS_TO_RUN seconds of looped playback (Vulkan lavapipe when there is no GPU), and fails if
# it panics, exits non-zero, renders no face frames, or its screenshot is blank.
# Prints the viewer's own fps line ("viewer: N frames in S s = F fps").
# Then live mode: `viewer --live-input assets/sample/spk1_s01.wav` (the sample played as if live,
# at real time), run twice and stopped at two moments of the take (1.45 s heard: the long "o:"
# of 1.36-1.635 s; 1.85 s heard: the pause of 1.635-2.025 s after it; the seconds count the take
# heard, not the start-up, and the playhead is held there for the screenshot however slow the
# frames); fails unless both screenshots show a face and the two faces differ.
#
#   scripts/viewer-smoke.sh [SECONDS]        (default 10; release build: debug can be too slow)
#   KUCHIPAKU_BIN=path/to/kuchipaku scripts/viewer-smoke.sh
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-10}"
target="${CARGO_TARGET_DIR:-target}"
out="${SMOKE_OUT:-$target/viewer-smoke}"
mkdir -p "$out"
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}" NODEVICE_SELECT=1
export KUCHIPAKU_CONFIG_DIR="$out/config"
export KUCHIPAKU_VIEWER_SCREENSHOT="$out/screenshot.png"
rm -f "$KUCHIPAKU_VIEWER_SCREENSHOT"

if [ -n "${KUCHIPAKU_BIN:-}" ]; then
  cmd=("$KUCHIPAKU_BIN" viewer --exit-after "$secs")
elif [ -x "$target/release/kuchipaku" ] && "$target/release/kuchipaku" viewer --help >/dev/null 2>&1; then
  cmd=("$target/release/kuchipaku" viewer --exit-after "$secs")
else
  cargo build --release -q --bin kuchipaku
  cmd=("$target/release/kuchipaku" viewer --exit-after "$secs")
fi

echo "smoke: ${cmd[*]}"
set +e
timeout $((secs + 60)) xvfb-run -a -s '-screen 0 1280x720x24' "${cmd[@]}" >"$out/stdout.txt" 2>"$out/stderr.txt"
rc=$?
set -e
cat "$out/stdout.txt"
err="$out/stderr.txt"
fail() { echo "smoke: FAIL: $*"; tail -20 "$err"; exit 1; }
[ $rc -eq 0 ] || fail "exit status $rc"
grep -q "panicked" "$out/stderr.txt" && fail "panic"
grep -qE '^viewer: [0-9]+ frames in [0-9.]+ s = [0-9.]+ fps' "$out/stdout.txt" || fail "no fps line"
frames=$(sed -nE 's/^viewer: face rendered ([0-9]+) frames.*/\1/p' "$out/stdout.txt")
[ "${frames:-0}" -gt 0 ] || fail "the face was never rendered"
[ -s "$KUCHIPAKU_VIEWER_SCREENSHOT" ] || fail "no screenshot"
# A blank window compresses to almost nothing and has almost no distinct bytes once inflated.
python3 - "$KUCHIPAKU_VIEWER_SCREENSHOT" <<'PY' || fail "the screenshot is blank"
import struct, sys, zlib
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
pos, idat = 8, b""
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    if kind == b"IDAT":
        idat += data[pos + 8:pos + 8 + n]
    pos += 12 + n
raw = zlib.decompress(idat)
distinct = len(set(raw[::7]))
print(f"smoke: screenshot {len(data)} bytes, {distinct} distinct byte values")
sys.exit(0 if distinct > 40 and len(data) > 20000 else 1)
PY

bin="${cmd[0]}"
live_at=(1.45 1.85)
for at in "${live_at[@]}"; do
  shot="$out/live_$at.png"
  rm -f "$shot"
  err="$out/live_${at}_stderr.txt"
  echo "smoke: $bin viewer --live-input assets/sample/spk1_s01.wav --exit-after $at"
  set +e
  KUCHIPAKU_VIEWER_SCREENSHOT="$shot" timeout 120 xvfb-run -a -s '-screen 0 1280x720x24' \
    "$bin" viewer --live-input assets/sample/spk1_s01.wav --exit-after "$at" \
    >"$out/live_${at}_stdout.txt" 2>"$err"
  rc=$?
  set -e
  cat "$out/live_${at}_stdout.txt"
  [ $rc -eq 0 ] || fail "live: exit status $rc"
  grep -q "panicked" "$err" && fail "live: panic"
  frames=$(sed -nE 's/^viewer: face rendered ([0-9]+) frames.*/\1/p' "$out/live_${at}_stdout.txt")
  [ "${frames:-0}" -gt 0 ] || fail "live: the face was never rendered"
  [ -s "$shot" ] || fail "live: no screenshot"
done
# The face region (as in crates/viewer/tests/ui.rs) of the two live screenshots must differ.
python3 - "$out/live_${live_at[0]}.png" "$out/live_${live_at[1]}.png" <<'PY' || fail "live: the face did not move"
import struct, sys, zlib
X0, Y0, X1, Y1 = 300, 150, 700, 330

def rows(path, upto):
    data = open(path, "rb").read()
    pos, idat = 8, b""
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    assert depth == 8 and ctype in (2, 6), "8-bit RGB(A) expected"
    bpp = 4 if ctype == 6 else 3
    raw, stride, out, prev, i = zlib.decompress(idat), w * bpp, [], bytearray(w * bpp), 0
    for _ in range(min(h, upto)):
        f, line = raw[i], bytearray(raw[i + 1:i + 1 + stride])
        i += 1 + stride
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        out.append(line)
        prev = line
    return out, bpp

(ra, bpp), (rb, _) = rows(sys.argv[1], Y1), rows(sys.argv[2], Y1)
total = n = 0
for y in range(Y0, Y1):
    for x in range(X0, X1):
        for c in range(3):
            total += abs(ra[y][x * bpp + c] - rb[y][x * bpp + c])
            n += 1
d = total / n
print(f"smoke: live faces at {sys.argv[1]} and {sys.argv[2]} differ by {d:.2f} on average")
sys.exit(0 if d > 0.3 else 1)
PY
echo "smoke: OK"
