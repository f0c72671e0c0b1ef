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
# lavapipe (Vulkan on the CPU) for headless GPU tests, ALSA headers for audio output, Xvfb and the
# X11 client libraries for the viewer smoke test, a C toolchain for linking.
packages=(mesa-vulkan-drivers libvulkan1 libasound2-dev pkg-config xvfb xauth
          libxkbcommon-x11-0 libx11-xcb1 libxcursor1 libxi6 libxrandr2 gcc libc6-dev)
missing=()
if command -v dpkg-query >/dev/null 2>&1; then
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p")
  done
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
fi

echo "check: cargo test"
cargo test --workspace --locked

# The Khronos glTF validator on kuchipaku's animation export (npm package gltf-validator).
if [ $quick -eq 0 ]; then
  if command -v npm >/dev/null 2>&1 && command -v node >/dev/null 2>&1; then
    validator="$PWD/target/gltf-validator"
    if [ ! -d "$validator/node_modules/gltf-validator" ]; then
      mkdir -p "$validator"
      npm install --prefix "$validator" --no-audit --no-fund --silent gltf-validator@2.0.0-dev.3.10 >/dev/null
    fi
    echo "check: gltf-validator on exported animations"
    KUCHIPAKU_GLTF_VALIDATOR="$validator" \
      cargo test -q -p kuchipaku-morph --locked --test export -- --ignored exports_pass_the_khronos_validator
  elif [ "${CI:-}" = "true" ]; then
    echo "check: node and npm are needed in CI for the glTF validator" >&2
    exit 1
  else
    echo "check: skipping the glTF validator (install node and npm to run it)"
  fi
fi

if [ $quick -eq 0 ] && [ -x scripts/viewer-smoke.sh ]; then
  echo "check: viewer smoke test"
  scripts/viewer-smoke.sh
fi
echo "check: all passed"
