#!/usr/bin/env bash
# bench_truth.sh — Kire against ground truth, baselines side by side.
# Clips: Kire's demo figure rendered from the front and from 35 degrees to the
# side, and the rigged glTF characters of ../shared/data/characters (Xbot and
# Soldier walking) rendered by Blender (scripts/render_character.py) from the
# same two angles; exact joints and camera exported for every frame. For each: the raw BlazePose world
# landmarks (what a plain MediaPipe-to-BVH script gives), Kire's BVH with each
# model size, Kire without the tracker's smoothing (--static), and with
# emphasis. Prints a Markdown table and writes bench-truth.json.
# usage: bench/bench_truth.sh [BUILD] [OUT.json]
set -euo pipefail
BUILD="${1:-build}"
OUT="${2:-bench-truth.json}"
cd "$(dirname "$0")/.."
ROOT=$(pwd)
KIRE="$ROOT/$BUILD/kire"
# Renders are cached: re-rendered only when the renderer's sources change.
key=$(cat src/render/*.c include/kire/render.h | sha256sum | cut -c1-16)
CACHE="$BUILD/bench-cache/$key"
mkdir -p "$CACHE"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
echo "| clip | method | frames | MPJPE mm | PA-MPJPE mm | accel err mm/f² | jitter mm/f³ (truth) | foot slide mm/f | penetration / floating mm | bone std mm |"
echo "|---|---|---|---|---|---|---|---|---|---|"
echo "[" > "$T/all.json"
first=1
row() { # clip method json
  local j="$3"
  get() { echo "$j" | sed -n "s/.*\"$1\": \([-0-9.na]*\).*/\1/p"; }
  printf "| %s | %s | %s | %s | %s | %s | %s (%s) | %s | %s / %s | %s |\n" "$1" "$2" "$(get frames)" "$(get mpjpe_mm)" \
    "$(get pa_mpjpe_mm)" "$(get accel_err_mm)" "$(get jitter_mm)" "$(get jitter_true_mm)" "$(get foot_slide_mm)" \
    "$(get penetration_mm)" "$(get floating_mm)" "$(get bone_std_mm)"
  [[ $first == 1 ]] || echo "," >> "$T/all.json"
  first=0
  echo "{\"clip\": \"$1\", \"method\": \"$2\", \"scores\": $j}" >> "$T/all.json"
}
clips=()
for angle in 0 35; do
  clip="$CACHE/figure_${angle}.mp4"; truth="$CACHE/figure_${angle}.json"
  if [[ ! -f "$clip" || ! -f "$truth" ]]; then
    "$KIRE" render-demo -o "$clip" --truth "$truth" --seconds 4 --camera-angle "$angle" --force
  fi
  clips+=("figure ${angle}°|$clip|$truth")
done
# Blender renders of the shared characters (installed on demand; cached by script and character).
if [[ -d ../shared/data/characters ]]; then
  if ! command -v blender >/dev/null || ! dpkg-query -W -f='${Status}' python3-numpy 2>/dev/null | grep -q "ok installed"; then
    SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO="sudo"
    $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends blender python3-numpy >/dev/null
  fi
  bkey=$(sha256sum scripts/render_character.py | cut -c1-16)
  for spec in Xbot:walk Soldier:Walk; do
    ch=${spec%%:*}; act=${spec#*:}
    for angle in 0 35; do
      dir="$ROOT/$BUILD/bench-cache/blender-$bkey/${ch}_${act}_${angle}"
      if [[ ! -f "$dir/clip.mp4" ]]; then
        rm -rf "$dir"; mkdir -p "$dir"
        (cd "$dir" && blender -b --python "$ROOT/scripts/render_character.py" -- \
           "$ROOT/../shared/data/characters/$ch.glb" "$act" "$dir/frames" 72 "$angle" 640 480 >"$dir/blender.log" 2>&1) ||
          { echo "blender failed for $ch ($dir/blender.log)" >&2; continue; }
        ffmpeg -v error -y -framerate 24 -i "$dir/frames/frame_%04d.png" -pix_fmt yuv420p -c:v libx264 -crf 16 "$dir/clip.mp4" </dev/null
        mv "$dir/frames/truth.json" "$dir/truth.json"
        rm -rf "$dir/frames"
      fi
      clips+=("$ch ${act,,} ${angle}°|$dir/clip.mp4|$dir/truth.json")
    done
  done
fi
# One method: convert with the given options, score the BVH (or the landmarks).
method() { # name label kind(bvh|landmarks) convert-options...
  local name=$1 label=$2 kind=$3; shift 3
  rm -f "$T/m.bvh" "$T/m.json"
  if ! "$KIRE" convert "$clip" -o "$T/m.bvh" --landmarks "$T/m.json" --force -q "$@" 2>"$T/err"; then
    echo "| $name | $label: $(sed 's/^kire: //; s/|/\//g' "$T/err" | cut -c1-100) | | | | | | | | |"
    return
  fi
  if [[ $kind == bvh ]]; then row "$name" "$label" "$("$KIRE" score --truth "$truth" --bvh "$T/m.bvh")"
  else row "$name" "$label" "$("$KIRE" score --truth "$truth" --landmarks "$T/m.json")"; fi
}
for entry in "${clips[@]}"; do
  IFS='|' read -r name clip truth <<< "$entry"
  method "$name" "raw world landmarks (full)" landmarks
  for m in lite full heavy; do method "$name" "Kire BVH ($m)" bvh --model $m; done
  method "$name" "raw landmarks, no smoothing (--static)" landmarks --static
  method "$name" "Kire BVH, no smoothing (--static)" bvh --static
  method "$name" "Kire BVH + emphasis 1" bvh --emphasis 1
done
# Real clips (no ground truth): reprojection of the fitted skeleton on the image
# landmarks, and each output's own jitter and bone-length spread.
echo
echo "| real clip | frames | Kire reprojection px | jitter mm/f³: raw landmarks / Kire BVH | bone std mm: raw / Kire |"
echo "|---|---|---|---|---|"
for v in ../shared/data/videos/*.mp4 ../shared/data/videos/*.avi; do
  [[ -f "$v" ]] || continue
  msg=$("$KIRE" convert "$v" -o "$T/r.bvh" --landmarks "$T/r.json" --force 2>&1 | grep reprojection) || continue
  rp=$(echo "$msg" | sed -n 's/.*reprojection \([0-9.]*\) px.*/\1/p')
  a=$("$KIRE" score --landmarks "$T/r.json"); b=$("$KIRE" score --bvh "$T/r.bvh")
  g() { echo "$1" | sed -n "s/.*\"$2\": \([-0-9.na]*\).*/\1/p"; }
  echo "| $(basename "$v") | $(g "$b" frames) | $rp | $(g "$a" jitter_mm) / $(g "$b" jitter_mm) | $(g "$a" bone_std_mm) / $(g "$b" bone_std_mm) |"
  echo ",{\"clip\": \"$(basename "$v")\", \"method\": \"real clip\", \"reprojection_px\": $rp, \"landmarks\": $a, \"bvh\": $b}" >> "$T/all.json"
done
echo "]" >> "$T/all.json"
{ echo "{\"date\": \"$(date -u +%Y-%m-%d)\", \"machine\": \"$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')\", \"rows\": "; cat "$T/all.json"; echo "}"; } > "$OUT.tmp"
mv "$OUT.tmp" "$OUT"
echo
echo "figures written to $OUT"
