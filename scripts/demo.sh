#!/usr/bin/env bash
# demo.sh — the main job on the built-in default input.
# Until Kire renders its own demo clip (video-to-BVH issue), the input is a
# rendered person from ../shared/data (tfjs-models test data, Apache-2.0).
set -euo pipefail
BUILD="${1:-build}"
cd "$(dirname "$0")/.."
clip="${KIRE_DEMO_INPUT:-../shared/data/videos/synthetic_pose_1.mp4}"
if [[ ! -f "$clip" ]]; then
  echo "demo: input $clip not found (set KIRE_DEMO_INPUT=VIDEO)" >&2
  exit 3
fi
mkdir -p out
"$BUILD/kire" landmarks "$clip" -o out/demo_landmarks.json --force
echo "demo: wrote out/demo_landmarks.json"
