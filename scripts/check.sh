#!/usr/bin/env bash
# kuchipaku's whole check, as CI runs it: system packages (installed when missing), formatting,
# clippy, all tests (GPU tests on Mesa's lavapipe when the machine has no GPU), and the viewer
# smoke test under Xvfb.
#
#   scripts/check.sh            everything
#   scripts/check.sh --quick    tests only (no fmt/clippy/smoke)
set -euo pipefail
cd "$(dirname "$0")/.."

quick=0
[ "${1:-}" = "--quick" ] && quick=1

# --- system packages -------------------------------------------------------------------------
# lavapipe (Vulkan on the CPU) for headless GPU tests, the ALSA runtime library (loaded at run
# time; tests play a tone through ALSA's file device and capture through its file plugin, no
# headers needed to build),
# Xvfb and the X11 client libraries for the viewer smoke test, a C toolchain for linking
# (binutils brings readelf), node and npm for the Khronos glTF validator.
packages=(mesa-vulkan-drivers libvulkan1 libasound2 xvfb xauth
          libxkbcommon-x11-0 libx11-xcb1 libxcursor1 libxi6 libxrandr2 gcc libc6-dev binutils)
missing=()
if command -v dpkg-query >/dev/null 2>&1; then
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p")
  done
fi
# node and npm may come from elsewhere than Debian (nodesource ships npm inside nodejs).
if [ $quick -eq 0 ] && ! { command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1; }; then
  missing+=(nodejs npm)
fi
if [ ${#missing[@]} -gt 0 ]; then
  echo "check: installing ${missing[*]}"
  sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
if ! command -v cargo >/dev/null 2>&1; then
  echo "check: cargo not found: install Rust 1.95 or newer (https://rustup.rs), then run this again" >&2
  exit 1
fi

# --- GPU: use lavapipe when no other Vulkan driver is present ---------------------------------
export WGPU_BACKEND="${WGPU_BACKEND:-vulkan}"
export NODEVICE_SELECT=1
lvp=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json
if [ -z "${VK_ICD_FILENAMES:-}" ] && [ -f "$lvp" ] && \
   [ "$(ls /usr/share/vulkan/icd.d/ /etc/vulkan/icd.d/ 2>/dev/null | grep -vc lvp_icd)" -eq 0 ]; then
  export VK_ICD_FILENAMES="$lvp"
fi

if [ $quick -eq 0 ]; then
  echo "check: cargo fmt"
  cargo fmt --all -- --check
  echo "check: cargo clippy"
  cargo clippy --workspace --all-targets --locked -- -D warnings
  # A game embeds the runtime on its own wgpu (or none): morph without its `gpu` feature must
  # build, and nothing under the runtime may pull wgpu in.
  echo "check: kuchipaku-runtime without wgpu"
  cargo check -p kuchipaku-runtime --all-targets --locked
  if cargo tree -p kuchipaku-runtime -e normal --locked --prefix none | grep -qE '^wgpu'; then
    echo "check: kuchipaku-runtime depends on wgpu:" >&2
    cargo tree -p kuchipaku-runtime -e normal --locked -i wgpu >&2
    exit 1
  fi
fi

# The Khronos glTF validator (npm package gltf-validator) checks kuchipaku's animation export
# inside the one workspace test run below (crates/morph/tests/export.rs), so no second cargo
# invocation rebuilds wgpu and friends with another feature set. Without it that test says it
# skipped, and under CI=true it fails.
if [ $quick -eq 0 ]; then
  validator="$PWD/target/gltf-validator"
  if [ ! -d "$validator/node_modules/gltf-validator" ]; then
    mkdir -p "$validator"
    npm install --prefix "$validator" --no-audit --no-fund --silent gltf-validator@2.0.0-dev.3.10 >/dev/null
  fi
  export KUCHIPAKU_GLTF_VALIDATOR="$validator"
fi

echo "check: cargo test"
cargo test --workspace --locked

# Audio is loaded at run time: nothing in the build graph needs system headers (no alsa-sys,
# no pkg-config probe) and the binary names no audio library, so it starts without one.
if [ $quick -eq 0 ]; then
  echo "check: no audio library at build or link time"
  # Normal and build edges. pkg-config itself may appear (wayland-sys lists it, but in its
  # dlopen mode, the one wgpu uses, it probes nothing); the crates below always need headers.
  graph=$(cargo tree -e normal,build --workspace --locked --prefix none | sort -u)
  bad='^(alsa-sys|alsa|cpal|rodio|libpulse-sys|libpulse-binding|jack-sys|libudev-sys|system-deps|bindgen|cmake) '
  if grep -qE "$bad" <<<"$graph"; then
    echo "check: the dependency graph needs system headers at build time:" >&2
    grep -E "$bad" <<<"$graph" >&2
    exit 1
  fi
  cargo build --release --locked --bin kuchipaku
  bin="${CARGO_TARGET_DIR:-target}/release/kuchipaku"
  needed=$(readelf -d "$bin" | grep NEEDED || true)
  if grep -qiE 'asound|pulse|jack|pipewire' <<<"$needed"; then
    echo "check: $bin links an audio library:" >&2
    echo "$needed" >&2
    exit 1
  fi
  echo "check: $bin needs only: $(sed -nE 's/.*\[(.*)\]/\1/p' <<<"$needed" | tr '\n' ' ')"
fi

# The Bevy example is a workspace of its own (Bevy is on another wgpu than kuchipaku's): it is
# built and its headless test run here (Bevy's plugins, the bundled face's glTF scene, the
# MorphWeights system, no window and no GPU), with its own lock file.
if [ $quick -eq 0 ]; then
  echo "check: the Bevy example"
  cargo fmt --manifest-path examples/bevy/Cargo.toml -- --check
  cargo test --manifest-path examples/bevy/Cargo.toml --locked
fi

if [ $quick -eq 0 ] && [ -x scripts/viewer-smoke.sh ]; then
  echo "check: viewer smoke test"
  scripts/viewer-smoke.sh
fi
echo "check: all passed"
