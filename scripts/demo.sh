#!/usr/bin/env bash
# demo.sh — the main job on the built-in default input: Kire renders its own
# demo clip (a figure dancing in a room, out/demo_input.mp4, with its exact
# ground truth), then converts it to BVH like any user video.
set -euo pipefail
BUILD="${1:-build}"
cd "$(dirname "$0")/.."
mkdir -p out
clip="${KIRE_DEMO_INPUT:-}"
if [[ -z "$clip" ]]; then
  clip=out/demo_input.mp4
  "$BUILD/kire" render-demo -o "$clip" --truth out/demo_truth.json --truth-bvh out/demo_truth.bvh --force
fi
"$BUILD/kire" convert "$clip" -o out/demo.bvh --overlay out/demo_overlay.mp4 --landmarks out/demo_landmarks.json --force
echo "demo: wrote out/demo.bvh (open it in Blender: File > Import > Motion Capture (.bvh), scale 0.01),"
echo "      out/demo_overlay.mp4 (the fitted skeleton on the video) and out/demo_landmarks.json"
