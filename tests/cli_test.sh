#!/usr/bin/env bash
# cli_test.sh — the `kire` command as a user types it: bad inputs give one
# line, the documented exit code and no output file; a good run writes a
# landmark file; SIGINT mid-run leaves nothing behind.
set -u
KIRE="$1"
SHARED="${KIRE_SHARED_DATA:-$2}"
T=$(mktemp -d /tmp/kire-cli-XXXXXX)
trap 'rm -rf "$T"' EXIT
pass=0; failn=0
check() { # name expected_rc actual_rc [condition]
  if [[ "$2" == "$3" ]]; then pass=$((pass+1)); else echo "FAIL: $1 (exit $3, expected $2)"; failn=$((failn+1)); fi
}
no_output() { [[ ! -e "$1" ]] && ! ls -a "$(dirname "$1")" 2>/dev/null | grep -q '\.kire-'; }
expect_fail() { # name rc out args...
  local name=$1 rc=$2 out=$3; shift 3
  local msg; msg=$("$KIRE" "$@" 2>&1 >/dev/null); local got=$?
  check "$name" "$rc" "$got"
  [[ $(printf '%s\n' "$msg" | wc -l) -eq 1 && "$msg" == kire:* ]] || { echo "FAIL: $name: not one 'kire:' line: $msg"; failn=$((failn+1)); }
  no_output "$out" || { echo "FAIL: $name left an output file"; failn=$((failn+1)); }
}

expect_fail "missing input" 3 "$T/a.json" landmarks "$T/nope.mp4" -o "$T/a.json"
expect_fail "directory input" 3 "$T/a.json" landmarks "$T" -o "$T/a.json"
: > "$T/empty.mp4"
expect_fail "empty file" 4 "$T/a.json" landmarks "$T/empty.mp4" -o "$T/a.json"
echo "hello" > "$T/text.mp4"
expect_fail "text named .mp4" 4 "$T/a.json" landmarks "$T/text.mp4" -o "$T/a.json"
expect_fail "no output" 2 "$T/a.json" landmarks "$T/text.mp4"
expect_fail "bad model" 2 "$T/a.json" landmarks "$T/text.mp4" -o "$T/a.json" --model huge
expect_fail "unknown option" 2 "$T/a.json" landmarks "$T/text.mp4" -o "$T/a.json" --frobnicate
expect_fail "missing output folder" 3 "$T/no/dir/a.json" landmarks "$T/text.mp4" -o "$T/no/dir/a.json"
expect_fail "unknown command" 2 "$T/a.json" dance
ffmpeg -v error -f lavfi -i "color=c=gray:size=160x120:rate=10" -t 1 -pix_fmt yuv420p "$T/nobody.mp4" </dev/null
expect_fail "model folder missing" 3 "$T/a.json" landmarks "$T/nobody.mp4" -o "$T/a.json" --models "$T/nomodels"

# A video without a person still gives a landmark file (every frame "present": false).
"$KIRE" landmarks "$T/nobody.mp4" -o "$T/nobody.json" -q; check "no person" 0 $?
grep -q '"present": false' "$T/nobody.json" && ! grep -q '"present": true' "$T/nobody.json" || { echo "FAIL: nobody.json"; failn=$((failn+1)); }

# Emphasis on a BVH the test makes itself (the demo's true motion).
"$KIRE" render-demo -o "$T/demo.mp4" --seconds 2 --truth-bvh "$T/demo.bvh"; check "render-demo" 0 $?
"$KIRE" emphasize "$T/demo.bvh" -o "$T/demo_e.bvh" --strength 1 --stats "$T/stats.json" --plot "$T/plot.png" -q
check "emphasize" 0 $?
[[ -s "$T/demo_e.bvh" && -s "$T/stats.json" ]] || { echo "FAIL: emphasize outputs"; failn=$((failn+1)); }
[[ "$(head -c 8 "$T/plot.png" | od -An -tx1 | tr -d ' ')" == "89504e470d0a1a0a" ]] || { echo "FAIL: plot is not a PNG"; failn=$((failn+1)); }
grep -q '"left_hand"' "$T/stats.json" || { echo "FAIL: stats without limbs"; failn=$((failn+1)); }
"$KIRE" emphasize "$T/demo.bvh" -o "$T/demo_s.bvh" --preset snappy -q; check "preset" 0 $?
expect_fail "strength out of range" 2 "$T/x.bvh" emphasize "$T/demo.bvh" -o "$T/x.bvh" --strength 9
expect_fail "unknown preset" 2 "$T/x.bvh" emphasize "$T/demo.bvh" -o "$T/x.bvh" --preset wobbly
expect_fail "emphasize a video" 2 "$T/x.bvh" emphasize "$T/demo.mp4" -o "$T/x.bvh"
expect_fail "blocks without outputs" 2 "$T/x.bvh" blocks "$T/demo.bvh"
printf 'HIERARCHY\nROOT Hips\n{\n OFFSET 0 0\n}\n' > "$T/broken.bvh"
msg=$("$KIRE" emphasize "$T/broken.bvh" -o "$T/x.bvh" 2>&1); rc=$?
check "malformed BVH" 4 $rc
[[ "$msg" == *"broken.bvh:5:"* ]] || { echo "FAIL: malformed BVH message lacks file:line: $msg"; failn=$((failn+1)); }
expect_fail "bad limb override" 2 "$T/x.bvh" emphasize "$T/demo.bvh" -o "$T/x.bvh" --limbs "left_hand=Nope,B,C"
# Beats and the ceiling: the stats say what was found and eased; the paper's rules alone on request.
grep -q '"segmentation": "beats"' "$T/stats.json" && grep -q '"movements": {"count": [1-9]' "$T/stats.json" &&
  grep -q '"blocks_over_ceiling": 0' "$T/stats.json" || { echo "FAIL: stats.json lacks beats, movements or ceiling"; failn=$((failn+1)); }
"$KIRE" blocks "$T/demo.bvh" --segmentation seed --stats "$T/seed.json" -q; check "seed segmentation" 0 $?
grep -q '"segmentation": "seed"' "$T/seed.json" || { echo "FAIL: seed.json"; failn=$((failn+1)); }
expect_fail "bad segmentation" 2 "$T/x.bvh" emphasize "$T/demo.bvh" -o "$T/x.bvh" --segmentation bars
expect_fail "bad ceiling" 2 "$T/x.bvh" emphasize "$T/demo.bvh" -o "$T/x.bvh" --ceiling 0.5
# Resampling: a new frame rate over the same duration, never over its input.
"$KIRE" resample "$T/demo.bvh" -o "$T/demo24.bvh" --fps 24; check "resample" 0 $?
grep -q "Frame Time: 0.041666" "$T/demo24.bvh" || { echo "FAIL: resampled frame time"; failn=$((failn+1)); }
"$KIRE" emphasize "$T/demo24.bvh" -o "$T/demo24_e.bvh" -q; check "emphasize at 24 fps" 0 $?
expect_fail "resample without a rate" 2 "$T/x.bvh" resample "$T/demo.bvh" -o "$T/x.bvh"
expect_fail "resample bad rate" 2 "$T/x.bvh" resample "$T/demo.bvh" -o "$T/x.bvh" --fps 0
expect_fail "resample missing input" 3 "$T/x.bvh" resample "$T/nope.bvh" -o "$T/x.bvh" --fps 30
cp "$T/demo.bvh" "$T/same.bvh"
msg=$("$KIRE" resample "$T/same.bvh" -o "$T/same.bvh" --fps 24 --force 2>&1); rc=$?
check "resample onto its input" 2 $rc
cmp -s "$T/demo.bvh" "$T/same.bvh" || { echo "FAIL: resample overwrote its input"; failn=$((failn+1)); }
# Two outputs on one path, or an output on the input, are refused before any work (and leave the input as it was).
cp "$T/demo.bvh" "$T/keep.bvh"
expect_fail "stats onto the output" 2 "$T/y.bvh" emphasize "$T/demo.bvh" -o "$T/y.bvh" --stats "$T/y.bvh" --force
expect_fail "landmarks onto the output" 2 "$T/y.bvh" convert "$T/demo.mp4" -o "$T/y.bvh" --landmarks "$T/y.bvh"
"$KIRE" convert "$T/demo.mp4" -o "$T/z.bvh" --overlay "$T/demo.mp4" --force 2>/dev/null; check "overlay onto the input" 2 $?
"$KIRE" emphasize "$T/keep.bvh" -o "$T/keep.bvh" --force 2>/dev/null; check "emphasize onto its input" 2 $?
cmp -s "$T/demo.bvh" "$T/keep.bvh" || { echo "FAIL: an input was overwritten"; failn=$((failn+1)); }
[[ -s "$T/demo.mp4" ]] || { echo "FAIL: the video input was overwritten"; failn=$((failn+1)); }
# kire COMMAND --help prints the usage.
"$KIRE" convert --help | grep -q "kire convert INPUT" && "$KIRE" blocks --help >/dev/null; check "COMMAND --help" 0 $?
# Numbers a user cannot mean (nan, inf) are refused like any bad number; kire score writes JSON (null, never nan).
expect_fail "--still nan" 2 "$T/x.bvh" emphasize "$T/demo.bvh" -o "$T/x.bvh" --still nan
expect_fail "--strength inf" 2 "$T/x.bvh" emphasize "$T/demo.bvh" -o "$T/x.bvh" --strength inf
expect_fail "--fps nan" 2 "$T/x.bvh" resample "$T/demo.bvh" -o "$T/x.bvh" --fps nan
"$KIRE" score --bvh "$T/demo.bvh" > "$T/score.json"; check "score without truth" 0 $?
python3 -c "import json,sys; json.load(open(sys.argv[1]), parse_constant=lambda c: sys.exit('not JSON: ' + c))" "$T/score.json" ||
  { echo "FAIL: kire score is not JSON: $(cat "$T/score.json")"; failn=$((failn+1)); }
# MikuMikuDance: a BVH to VMD (leg IK, FK legs), VMD back through emphasis; bad VMD/PMX inputs refused.
"$KIRE" convert "$T/demo.bvh" -o "$T/demo.vmd" -q; check "BVH to VMD" 0 $?
[[ $(head -c 25 "$T/demo.vmd") == "Vocaloid Motion Data 0002" ]] || { echo "FAIL: demo.vmd header"; failn=$((failn+1)); }
"$KIRE" convert "$T/demo.bvh" -o "$T/demo_fk.out" --format vmd --fk-legs -q; check "--format vmd --fk-legs" 0 $?
"$KIRE" emphasize "$T/demo.vmd" -o "$T/demo_e.vmd" --stats "$T/vmd_stats.json" -q; check "emphasize a VMD" 0 $?
grep -q '"movements": {"count": [1-9]' "$T/vmd_stats.json" || { echo "FAIL: VMD emphasis stats"; failn=$((failn+1)); }
"$KIRE" emphasize "$T/demo.vmd" -o "$T/demo_vmd.bvh" -q; check "VMD to BVH" 0 $?
head -c 1000 "$T/demo.vmd" > "$T/cut.vmd"
expect_fail "truncated VMD" 4 "$T/x.vmd" emphasize "$T/cut.vmd" -o "$T/x.vmd"
echo "not a model" > "$T/bad.pmx"
expect_fail "bad PMX" 4 "$T/x.vmd" convert "$T/demo.bvh" -o "$T/x.vmd" --pmx "$T/bad.pmx"
expect_fail "missing PMX" 3 "$T/x.vmd" convert "$T/demo.bvh" -o "$T/x.vmd" --pmx "$T/nope.pmx"
expect_fail "bad --format" 2 "$T/x.vmd" convert "$T/demo.bvh" -o "$T/x.vmd" --format fbx
expect_fail "VMD emphasis with holds" 4 "$T/x.vmd" emphasize "$T/demo.vmd" -o "$T/x.vmd" --hold 0.5
# convert with emphasis on the rendered clip
"$KIRE" convert "$T/demo.mp4" -o "$T/demo_c.bvh" --emphasis 1 --overlay "$T/ov.mp4" -q; check "convert --emphasis" 0 $?
[[ -s "$T/demo_c.bvh" && -s "$T/ov.mp4" ]] || { echo "FAIL: convert outputs"; failn=$((failn+1)); }
# a video with nobody: convert refuses, no output
expect_fail "convert without a person" 6 "$T/nb.bvh" convert "$T/nobody.mp4" -o "$T/nb.bvh"

clip="$SHARED/videos/synthetic_pose_1.mp4"
if [[ -f "$clip" ]]; then
  out="$T/出力 with space.json"
  cp "$clip" "$T/動画 clip.mp4"
  "$KIRE" landmarks "$T/動画 clip.mp4" -o "$out" -q; check "unicode paths" 0 $?
  [[ $(grep -c '"present": true' "$out") -ge 100 ]] || { echo "FAIL: too few frames with a person"; failn=$((failn+1)); }
  expect_fail "existing output" 7 "$T/x" landmarks "$clip" -o "$out"
  "$KIRE" landmarks "$clip" -o "$out" --force --start 1 --end 2 -q; check "force + range" 0 $?
  n=$(grep -c '"frame":' "$out"); [[ $n -ge 29 && $n -le 31 ]] || { echo "FAIL: --start/--end gave $n frames"; failn=$((failn+1)); }
  # SIGINT mid-run: prompt exit 130, nothing written.
  "$KIRE" landmarks "$clip" -o "$T/int.json" --backend reference -q & pid=$!
  sleep 1.5; kill -INT $pid; wait $pid; check "SIGINT" 130 $?
  no_output "$T/int.json" || { echo "FAIL: SIGINT left output"; failn=$((failn+1)); }
fi
# The person gone for 1 s in the middle (grey frames): the gap is held and the summary says so,
# and the BVH keeps the video's timeline (2 s of clip, 3 s in all: 90 frames).
ffmpeg -v error -y -i "$T/demo.mp4" -filter_complex \
  "[0:v]trim=0:1,setpts=PTS-STARTPTS[a];color=c=gray:s=640x480:d=1:r=30[g];[0:v]trim=1:2,setpts=PTS-STARTPTS[b];[a][g][b]concat=n=3:v=1[v]" \
  -map "[v]" -pix_fmt yuv420p "$T/gap.mp4" </dev/null
msg=$("$KIRE" convert "$T/gap.mp4" -o "$T/gap.bvh" 2>&1); check "convert with a long gap" 0 $?
grep -q "30 held (a gap longer than 0.5 s)" <<< "$msg" || { echo "FAIL: long gap not reported: $msg"; failn=$((failn+1)); }
grep -q "cut" <<< "$msg" && { echo "FAIL: the same person before and after a gap taken for a cut: $msg"; failn=$((failn+1)); }
grep -q "^Frames: 90" "$T/gap.bvh" || { echo "FAIL: gap.bvh frames: $(grep Frames: "$T/gap.bvh")"; failn=$((failn+1)); }
# A cut in the video: the second second's picture moved 200 px to the right. The summary names it.
ffmpeg -v error -y -i "$T/demo.mp4" -filter_complex \
  "[0:v]trim=0:1,setpts=PTS-STARTPTS[a];[0:v]trim=1:2,setpts=PTS-STARTPTS,pad=840:480:200:0,crop=640:480:0:0[b];[a][b]concat=n=2:v=1[v]" \
  -map "[v]" -pix_fmt yuv420p "$T/cut.mp4" </dev/null
msg=$("$KIRE" convert "$T/cut.mp4" -o "$T/cut.bvh" 2>&1); check "convert with a cut" 0 $?
grep -q "1 cut where the person jumped .* at 1.0[0-9] s" <<< "$msg" || { echo "FAIL: the cut not reported: $msg"; failn=$((failn+1)); }
echo "$pass passed, $failn failed"
[[ $failn -eq 0 ]]
