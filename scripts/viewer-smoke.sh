#!/usr/bin/env bash
# Viewer smoke test: runs the real viewer under Xvfb at 1280x720 on the bundled sample for
# $SECONDS_TO_RUN seconds of looped playback (Vulkan lavapipe when there is no GPU), and fails if
# it panics, exits non-zero, renders no face frames, or its screenshot is blank.
# Prints the viewer's own fps line ("viewer: N frames in S s = F fps").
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
fail() { echo "smoke: FAIL: $*"; tail -20 "$out/stderr.txt"; exit 1; }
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
echo "smoke: OK"
