#!/usr/bin/env bash
# setup.sh — installs everything Kire needs on a fresh Debian 12 machine:
# the build tools and -dev libraries (apt) and the BlazePose models (npm
# package @mediapipe/pose, checked by sha256, kept outside git in models/).
# Quick when everything is already there. Usage: scripts/setup.sh [--tests]
# (--tests adds what only the tests use: Debian's Chromium and the npm
# packages of tests/threejs, for the three.js BVHLoader test).
set -euo pipefail
cd "$(dirname "$0")/.."

APT_PKGS=(cmake make gcc pkg-config ca-certificates
          libavformat-dev libavcodec-dev libswscale-dev libavutil-dev ffmpeg
          libxnnpack-dev libpthreadpool-dev libcmocka-dev libcairo2-dev libmicrohttpd-dev time valgrind)
command -v npm >/dev/null 2>&1 || APT_PKGS+=(nodejs npm)
[[ "${1:-}" == "--tests" ]] && APT_PKGS+=(chromium parallel python3)

missing=()
for p in "${APT_PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# ---- models ----
POSE_PKG="@mediapipe/pose@0.5.1675469404"
declare -A SHA=(
  [pose_detection.tflite]=a63c614bef30d35947f13be361820b1e4e3bec9cfeebf4d11216a18373108e85
  [pose_landmark_lite.tflite]=f17bfbecadb61c3be1baa8b8d851cc6619c870a87167b32848ad20db306b9d61
  [pose_landmark_full.tflite]=e9a5c5cb17f736fafd4c2ec1da3b3d331d6edbe8a0d32395855aeb2cdfd64b9f
  [pose_landmark_heavy.tflite]=59e42d71bcd44cbdbabc419f0ff76686595fd265419566bd4009ef703ea8e1fe
)
models_ok() {
  for f in "${!SHA[@]}"; do
    [[ -f "models/$f" ]] || return 1
    [[ "$(sha256sum "models/$f" | cut -d' ' -f1)" == "${SHA[$f]}" ]] || return 1
  done
}
if ! models_ok; then
  echo "setup: fetching BlazePose models from npm ($POSE_PKG)" >&2
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  (cd "$tmp" && npm pack --silent "$POSE_PKG" >/dev/null && tar xzf ./*.tgz)
  mkdir -p models
  for f in pose_landmark_lite.tflite pose_landmark_full.tflite pose_landmark_heavy.tflite; do
    cp "$tmp/package/$f" "models/$f.part"
  done
  # The detector ships as the packed-assets bundle: bytes 0..2962288 are pose_detection.tflite.
  head -c 2962288 "$tmp/package/pose_solution_packed_assets.data" > models/pose_detection.tflite.part
  for f in "${!SHA[@]}"; do
    got=$(sha256sum "models/$f.part" | cut -d' ' -f1)
    if [[ "$got" != "${SHA[$f]}" ]]; then
      echo "setup: $f has sha256 $got, expected ${SHA[$f]}; refusing it" >&2
      rm -f models/*.part; exit 1
    fi
    mv "models/$f.part" "models/$f"
  done
  echo "setup: models installed in models/" >&2
fi

# ---- Kire Studio's page: three.js from npm (pinned in studio/package.json), served by kire studio ----
if [[ ! -f studio/node_modules/three/build/three.module.js ]]; then
  echo "setup: fetching three.js for Kire Studio (npm)" >&2
  (cd studio && npm install --silent --no-audit --no-fund --no-package-lock >/dev/null) ||
    echo "setup: npm install in studio/ failed; kire studio will say so" >&2
fi

# ---- test-only npm packages (three.js, playwright-core; versions pinned in package.json) ----
if [[ "${1:-}" == "--tests" ]]; then
  if [[ ! -d tests/threejs/node_modules/three || ! -d tests/threejs/node_modules/playwright-core ||
        ! -d tests/threejs/node_modules/mmd-parser || ! -d tests/threejs/node_modules/babylon-mmd ||
        ! -d tests/threejs/node_modules/three-stdlib ]]; then
    echo "setup: installing the three.js test's npm packages" >&2
    (cd tests/threejs && npm install --silent --no-audit --no-fund --no-package-lock --legacy-peer-deps >/dev/null) ||
      echo "setup: npm install failed; the three.js test will be skipped" >&2
  fi
fi
