#!/usr/bin/env bash
# blender_test.sh — Kire's BVH opens in Blender's own BVH importer with its
# 21 bones, the frame rate and the hips at standing height. Skipped (77)
# where Blender is not installed (it is large; `apt-get install blender`).
set -u
KIRE="$1"
command -v blender >/dev/null || { echo "blender not installed: skipped"; exit 77; }
T=$(mktemp -d /tmp/kire-blender-XXXXXX)
trap 'rm -rf "$T"' EXIT
"$KIRE" render-demo -o "$T/d.mp4" --seconds 2 --force && "$KIRE" convert "$T/d.mp4" -o "$T/d.bvh" -q || exit 1
here=$(cd "$(dirname "$0")" && pwd)
out=$(cd "$T" && timeout 300 blender -b --python "$here/blender_import_bvh.py" -- "$T/d.bvh" 2>&1 | grep BLENDER_BVH)
echo "$out"
[[ "$out" == *"21 bones"* && "$out" == *"fps 30"* ]] || { echo "FAIL: Blender import"; exit 1; }
z=$(echo "$out" | sed -n 's/.*hips z \([0-9.-]*\).*/\1/p')
awk -v z="$z" 'BEGIN { exit !(z > 0.6 && z < 1.2) }' || { echo "FAIL: hips at $z m"; exit 1; }
echo "1 passed, 0 failed"
