#!/usr/bin/env bash
# bench_truth.sh — Kire against ground truth, baselines side by side.
# Clips: Kire's demo figure rendered from the front and from 35 degrees to the
# side, playing its built-in motion and the shared mocap (Bandai Namco walk,
# kick, dance; CMU salsa: travel, turns, real foot contacts; the walk also
# from 90 degrees, crossing the picture), an MMD dance (WAVEFILE, its legs
# by the model's leg IK), and the rigged
# glTF characters of ../shared/data/characters (Xbot and Soldier walking)
# rendered by Blender (scripts/render_character.py) from the same two
# angles; exact joints and camera exported for every frame. For each: the
# raw BlazePose world landmarks (what a plain MediaPipe-to-BVH script gives),
# Kire's per-frame fit (--per-frame with one look a frame, Kire 0.1), Kire's
# whole-clip solve with each model size (two looks a frame, the default), with
# one look (--second-look once), from landmarks detected on every frame
# (--static), and with emphasis. Prints a Markdown table and writes bench-truth.json.
# usage: bench/bench_truth.sh [BUILD] [OUT.json]
# KIRE_BENCH_METHODS=REGEX keeps only the methods whose label matches (and
# skips the real clips), e.g. 'emphasis|solve \(full\)' for a change to emphasis.
set -euo pipefail
BUILD="${1:-build}"
OUT="${2:-bench-truth.json}"
cd "$(dirname "$0")/.."
ROOT=$(pwd)
KIRE="$ROOT/$BUILD/kire"
# Renders are cached: re-rendered only when the renderer's sources change.
key=$(cat src/render/*.c src/kire/render.h | sha256sum | cut -c1-16)
CACHE="$BUILD/bench-cache/$key"
mkdir -p "$CACHE"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
echo "| clip | method | frames | MPJPE mm | PA-MPJPE mm | accel err mm/f² | jitter mm/f³ (truth) | foot slide mm/f | penetration / floating mm | bone std mm | hand peak | hand turn jitter °/f³ (truth) | L/R swapped frames | twisted frames |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
echo "[" > "$T/all.json"
first=1
row() { # clip method json
  local j="$3"
  get() { echo "$j" | sed -n "s/.*\"$1\": \([-0-9.a-z]*\).*/\1/p"; }
  printf "| %s | %s | %s | %s | %s | %s | %s (%s) | %s | %s / %s | %s | %s | %s (%s) | %s | %s |\n" "$1" "$2" "$(get frames)" \
    "$(get mpjpe_mm)" "$(get pa_mpjpe_mm)" "$(get accel_err_mm)" "$(get jitter_mm)" "$(get jitter_true_mm)" \
    "$(get foot_slide_mm)" "$(get penetration_mm)" "$(get floating_mm)" "$(get bone_std_mm)" "$(get hand_peak_ratio)" \
    "$(get hand_turn_jitter_deg)" "$(get hand_turn_jitter_true_deg)" "$(get swapped_frames)" "$(get twisted_frames)"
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
# Kire's figure playing the shared mocap (name:file:start s:seconds), 1280x720.
if [[ -d ../shared/data/bvh ]]; then
  for spec in "walk:bandai-namco/dataset-1_walk_normal_001:3:4" "kick:bandai-namco/dataset-1_kick_normal_001:0:8" \
              "dance:bandai-namco/dataset-1_dance-short_normal_001:25:8" "salsa:cmu/salsa_60_01:0:8"; do
    IFS=: read -r mn mf ms mlen <<< "$spec"
    angles="0 35"; [[ $mn == walk ]] && angles="0 35 90" # the walk also from the side: across the picture
    for angle in $angles; do
      clip="$CACHE/${mn}_${angle}.mp4"; truth="$CACHE/${mn}_${angle}.json"
      if [[ ! -f "$clip" || ! -f "$truth" ]]; then
        "$KIRE" render-demo -o "$clip" --truth "$truth" --motion "../shared/data/bvh/$mf.bvh" --motion-start "$ms" \
          --seconds "$mlen" --size 1280x720 --camera-angle "$angle" --force
      fi
      clips+=("mocap $mn ${angle}°|$clip|$truth")
    done
  done
fi
# Kire's figure dancing a real MMD choreography: WAVEFILE (hino) on Miku v2, 12 s from 30 s (steps,
# turns, arm waves, wide stances), its legs posed by the model's own leg IK (kire emphasize --strength 0
# to a BVH: kire_mmd_bake), from the front and 35 degrees; cached by the renderer's and the MMD code's sources.
vmd=../shared/data/mmd/motions/wavefile/wavefile_v2.vmd pmd=../shared/data/mmd/models/miku_v2/miku_v2.pmd
if [[ -f $vmd && -f $pmd ]]; then
  mkey=$(cat src/mmd/*.c | sha256sum | cut -c1-8)
  for angle in 0 35; do
    clip="$CACHE/mmd-${mkey}_wavefile_${angle}.mp4"; truth="$CACHE/mmd-${mkey}_wavefile_${angle}.json"
    if [[ ! -f "$clip" || ! -f "$truth" ]]; then
      [[ -f "$T/wavefile.bvh" ]] || "$KIRE" emphasize "$vmd" --pmx "$pmd" --strength 0 -o "$T/wavefile.bvh" -q --force
      "$KIRE" render-demo -o "$clip" --truth "$truth" --motion "$T/wavefile.bvh" --motion-start 30 --seconds 12 \
        --size 1280x720 --camera-angle "$angle" --force
    fi
    clips+=("MMD dance ${angle}°|$clip|$truth")
  done
fi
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
# One method: convert with the given options, score the BVH (or, for the
# raw baseline, the landmarks of `kire landmarks`: MediaPipe's own smoothing).
method() { # name label kind(bvh|landmarks) options...
  local name=$1 label=$2 kind=$3; shift 3
  [[ -z "${KIRE_BENCH_METHODS:-}" || "$label" =~ $KIRE_BENCH_METHODS ]] || return 0
  rm -f "$T/m.bvh" "$T/m.json"
  if [[ $kind == landmarks ]]; then run=("$KIRE" landmarks "$clip" -o "$T/m.json"); else run=("$KIRE" convert "$clip" -o "$T/m.bvh"); fi
  if ! "${run[@]}" --force -q "$@" 2>"$T/err"; then
    echo "| $name | $label: $(sed 's/^kire: //; s/|/\//g' "$T/err" | cut -c1-100) | | | | | | | | |"
    return
  fi
  if [[ $kind == bvh ]]; then row "$name" "$label" "$("$KIRE" score --truth "$truth" --bvh "$T/m.bvh")"
  else row "$name" "$label" "$("$KIRE" score --truth "$truth" --landmarks "$T/m.json")"; fi
}
for entry in "${clips[@]}"; do
  IFS='|' read -r name clip truth <<< "$entry"
  method "$name" "raw world landmarks (full)" landmarks
  method "$name" "Kire per-frame fit (--per-frame)" bvh --per-frame --second-look once
  for m in lite full heavy; do method "$name" "Kire whole-clip solve ($m)" bvh --model $m; done
  method "$name" "Kire whole-clip solve, one look (--second-look once)" bvh --second-look once
  method "$name" "raw landmarks, detect every frame (--static)" landmarks --static
  method "$name" "Kire whole-clip solve, --static" bvh --static
  method "$name" "Kire whole-clip solve + emphasis 1" bvh --emphasis 1
  method "$name" "silhouette estimator (seed, BlazePose's mask)" bvh --estimator silhouette
done
# Real clips (no ground truth): reprojection of the fitted skeleton on the image
# landmarks, and each output's own jitter and bone-length spread.
echo
echo "| real clip | frames | reprojection px: per-frame / whole-clip | jitter mm/f³: raw landmarks / per-frame / whole-clip | hand turn jitter °/f³: raw / per-frame / whole-clip | bone std mm: raw / Kire |"
echo "|---|---|---|---|---|---|"
for v in ../shared/data/videos/*.mp4 ../shared/data/videos/*.avi; do
  [[ -f "$v" && -z "${KIRE_BENCH_METHODS:-}" ]] || continue
  "$KIRE" landmarks "$v" -o "$T/r.json" --force -q || continue
  msg=$("$KIRE" convert "$v" -o "$T/r.bvh" --force 2>&1 | grep reprojection) || continue
  msgp=$("$KIRE" convert "$v" -o "$T/p.bvh" --per-frame --second-look once --force 2>&1 | grep reprojection) || continue
  rp=$(echo "$msg" | sed -n 's/.*reprojection \([0-9.]*\) px.*/\1/p'); rpp=$(echo "$msgp" | sed -n 's/.*reprojection \([0-9.]*\) px.*/\1/p')
  a=$("$KIRE" score --landmarks "$T/r.json"); b=$("$KIRE" score --bvh "$T/r.bvh"); p=$("$KIRE" score --bvh "$T/p.bvh")
  g() { echo "$1" | sed -n "s/.*\"$2\": \([-0-9.na]*\).*/\1/p"; }
  echo "| $(basename "$v") | $(g "$b" frames) | $rpp / $rp | $(g "$a" jitter_mm) / $(g "$p" jitter_mm) / $(g "$b" jitter_mm) | $(g "$a" hand_turn_jitter_deg) / $(g "$p" hand_turn_jitter_deg) / $(g "$b" hand_turn_jitter_deg) | $(g "$a" bone_std_mm) / $(g "$b" bone_std_mm) |"
  echo ",{\"clip\": \"$(basename "$v")\", \"method\": \"real clip\", \"reprojection_px\": $rp, \"reprojection_per_frame_px\": $rpp, \"landmarks\": $a, \"per_frame\": $p, \"bvh\": $b}" >> "$T/all.json"
done
# The seed's silhouette feature points (issue 16) on Kire's renders: the head top, hand tips
# and toe tips against the truth's pixels, from the silhouette estimator and from BlazePose.
if [[ -z "${KIRE_BENCH_METHODS:-}" || "silhouette" =~ $KIRE_BENCH_METHODS ]]; then
  echo
  echo "Silhouette estimator against BlazePose, 2D: share of the frames where each point sticks out with the point within 25 px per 640 px of width, and the mean distance"
  echo
  pairs=()
  for v in "$CACHE"/*.mp4; do [[ -f "${v%.mp4}.json" ]] && pairs+=("$v" "${v%.mp4}.json"); done
  ((${#pairs[@]})) && "$ROOT/$BUILD/kire_bench_silhouette" "${pairs[@]}"
fi
echo "]" >> "$T/all.json"
{ echo "{\"date\": \"$(date -u +%Y-%m-%d)\", \"machine\": \"$(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //')\", \"rows\": "; cat "$T/all.json"; echo "}"; } > "$OUT.tmp"
mv "$OUT.tmp" "$OUT"
echo
echo "figures written to $OUT"
