#!/usr/bin/env bash
# mmd_player_test.sh — Kire's VMD played by a real MMD player: three-stdlib's
# MMDLoader and MMDAnimationHelper (MMD's CCD leg IK on) in headless Chromium
# (npm playwright-core, Debian chromium), on the shared MMD models. The
# wrists and ankles the player shows, after its IK, are compared with where
# Kire put them (tests/mmd_pose_dump: Kire's FK, the ankles at their 足ＩＫ
# targets): within 2 cm; and on a mocap walk, feet Kire planted stay planted
# in the player (under 5 mm/frame); a real dance converted to BVH has its
# ankles and toes where the player's IK puts them (within 1 cm). Saves
# mmd_player.png beside the test binaries. Skipped (77) without Chromium,
# the npm packages or the models.
set -u
KIRE="$1"
SHARED="${KIRE_SHARED_DATA:-$2}"
DUMP="$(dirname "$KIRE")/tests/mmd_pose_dump"
here=$(cd "$(dirname "$0")" && pwd)
[[ -x /usr/bin/chromium && -d "$here/threejs/node_modules/three-stdlib" && -d "$here/threejs/node_modules/playwright-core" ]] ||
  { echo "chromium or tests/threejs/node_modules (three-stdlib) missing: skipped"; exit 77; }
models=()
for m in mmd/models/miku_v2/miku_v2.pmd mmd/models/gene/Gene_light.pmx; do [[ -f "$SHARED/$m" ]] && models+=("$SHARED/$m"); done
[[ ${#models[@]} -gt 0 ]] || { echo "no shared MMD model: skipped"; exit 77; }
T=$(mktemp -d /tmp/kire-mmdplayer-XXXXXX)
trap 'rm -rf "$T"' EXIT
fail=0
bones=左手首,右手首,左足首,右足首
"$KIRE" render-demo -o "$T/d.mp4" --seconds 2 --truth-bvh "$T/d.bvh" >/dev/null 2>&1 || { echo "FAIL: render-demo"; exit 1; }
walk="$SHARED/bvh/bandai-namco/dataset-1_walk_normal_001.bvh"
for model in "${models[@]}"; do
  name=$(basename "$model")
  # 1. Kire's demo motion: wrists and ankles where Kire put them.
  scale=$("$KIRE" convert "$T/d.bvh" -o "$T/$name.d.vmd" --pmx "$model" 2>&1 | sed -n 's/.* \([0-9.]*\) m per MMD unit.*/\1/p')
  [[ -n "$scale" ]] || { echo "FAIL: $name: convert"; fail=1; continue; }
  frames=$(seq 0 5 55)
  timeout 180 node "$here/threejs/mmd_run.mjs" "$model" "$T/$name.d.vmd" "$(dirname "$KIRE")/tests/mmd_player.png" "$bones" $frames > "$T/player.txt" ||
    { echo "FAIL: $name: the player page"; fail=1; continue; }
  "$DUMP" "$model" "$T/$name.d.vmd" "$bones" $frames > "$T/kire.txt"
  n=$(wc -l < "$T/kire.txt")
  res=$(join -j1 <(awk '{print $1":"$2, $3, $4, $5}' "$T/kire.txt" | sort) <(awk '{print $1":"$2, $3, $4, $5}' "$T/player.txt" | sort) |
        awk -v s="$scale" '{d=sqrt(($2-$5)^2+($3-$6)^2+($4-$7)^2)*s*100; if (d>w) w=d; n++} END {printf "%d %.2f", n, w}')
  echo "$name, demo motion: ${res%% *} of $n wrist/ankle positions compared, farthest ${res##* } cm from Kire's (after the player's IK)"
  [[ ${res%% *} == "$n" && $n -gt 0 ]] && awk -v w="${res##* }" 'BEGIN { exit !(w < 2.0) }' || { echo "FAIL: $name: the player's limbs are not where Kire put them"; fail=1; }
  # 1b. The same as keyframes at the control points: the player reads Kire's Bezier curves as Kire does.
  "$KIRE" convert "$T/d.bvh" -o "$T/$name.k.vmd" --pmx "$model" --emphasis 1 --keys blocks -q || fail=1
  frames=$(seq 1 3 58)
  timeout 180 node "$here/threejs/mmd_run.mjs" "$model" "$T/$name.k.vmd" "$T/k.png" "$bones" $frames > "$T/kp.txt" || { echo "FAIL: $name: keyframes page"; fail=1; }
  "$DUMP" "$model" "$T/$name.k.vmd" "$bones" $frames > "$T/kk.txt"
  res=$(join -j1 <(awk '{print $1":"$2, $3, $4, $5}' "$T/kk.txt" | sort) <(awk '{print $1":"$2, $3, $4, $5}' "$T/kp.txt" | sort) |
        awk -v s="$scale" '{d=sqrt(($2-$5)^2+($3-$6)^2+($4-$7)^2)*s*100; if (d>w) w=d; n++} END {printf "%d %.2f", n, w}')
  echo "$name, keyframes at the control points: ${res%% *} positions between and on keys, farthest ${res##* } cm from Kire's curves"
  [[ ${res%% *} -gt 40 ]] && awk -v w="${res##* }" 'BEGIN { exit !(w < 2.0) }' || { echo "FAIL: $name: the player reads the curves otherwise"; fail=1; }
  # 2. A mocap walk: feet Kire planted stay planted in the player.
  [[ -f "$walk" ]] || continue
  scale=$("$KIRE" convert "$walk" -o "$T/$name.w.vmd" --pmx "$model" 2>&1 | sed -n 's/.* \([0-9.]*\) m per MMD unit.*/\1/p')
  [[ -n "$scale" ]] || { echo "FAIL: $name: convert the walk"; fail=1; continue; }
  frames=$(seq 0 1 119)
  timeout 180 node "$here/threejs/mmd_run.mjs" "$model" "$T/$name.w.vmd" "$T/w.png" 左足首,右足首 $frames > "$T/wp.txt" || { echo "FAIL: $name: walk page"; fail=1; continue; }
  "$DUMP" "$model" "$T/$name.w.vmd" 左足首,右足首 $frames > "$T/wk.txt"
  # Frame by frame per foot: Kire's target speed, the player's ankle speed (mm/frame).
  res=$(join -j1 <(awk '{print $2":"sprintf("%04d",$1), $3, $4, $5}' "$T/wk.txt" | sort) <(awk '{print $2":"sprintf("%04d",$1), $3, $4, $5}' "$T/wp.txt" | sort) |
        awk -v s="$scale" '{split($1,k,":"); if (k[1]==foot && n0) { kt=sqrt(($2-a)^2+($3-b)^2+($4-c)^2)*s*1000; pl=sqrt(($5-d)^2+($6-e)^2+($7-f)^2)*s*1000;
               if (kt < 1) { sum+=pl; cnt++; if (pl>mx) mx=pl } } foot=k[1]; a=$2; b=$3; c=$4; d=$5; e=$6; f=$7; n0=1 }
             END {printf "%d %.2f %.2f", cnt, cnt ? sum/cnt : 0, mx}')
  read -r cnt mean mx <<< "$res"
  echo "$name, mocap walk: $cnt planted foot-frames, the player's ankle moves $mean mm/frame on average (at most $mx)"
  [[ $cnt -gt 10 ]] && awk -v m="$mean" 'BEGIN { exit !(m < 5.0) }' || { echo "FAIL: $name: planted feet slide in the player"; fail=1; }
done
# 3. Kire's emphasis on a real MMD dance: the player shows the emphasised hands where Kire put them.
miku="$SHARED/mmd/models/miku_v2/miku_v2.pmd" dance="$SHARED/mmd/motions/wavefile/wavefile_v2.vmd"
if [[ -f "$miku" && -f "$dance" ]]; then
  "$KIRE" emphasize "$dance" -o "$T/wave_kire.vmd" --pmx "$miku" -q || fail=1
  frames=$(seq 100 97 1500)
  timeout 300 node "$here/threejs/mmd_run.mjs" "$miku" "$T/wave_kire.vmd" "$T/wave.png" 左手首,右手首 $frames > "$T/ep.txt" || { echo "FAIL: emphasised dance page"; fail=1; }
  "$DUMP" "$miku" "$T/wave_kire.vmd" 左手首,右手首 $frames > "$T/ek.txt"
  res=$(join -j1 <(awk '{print $1":"$2, $3, $4, $5}' "$T/ek.txt" | sort) <(awk '{print $1":"$2, $3, $4, $5}' "$T/ep.txt" | sort) |
        awk '{d=sqrt(($2-$5)^2+($3-$6)^2+($4-$7)^2)*8; if (d>w) w=d; n++} END {printf "%d %.2f", n, w}')
  echo "wavefile emphasised by Kire on Miku: ${res%% *} hand positions, farthest ${res##* } cm (at 8 cm per unit) from Kire's"
  [[ ${res%% *} -gt 20 ]] && awk -v w="${res##* }" 'BEGIN { exit !(w < 2.0) }' || { echo "FAIL: the player's hands are not Kire's"; fail=1; }
  # 4. The dance as a BVH (which has no IK: Kire poses the legs by the model's leg and toe IK): the
  #    ankles and toes where the player's IK puts them.
  "$KIRE" emphasize "$dance" -o "$T/wave.bvh" --pmx "$miku" --strength 0 -q || fail=1
  frames=$(seq 380 60 2780)
  feet=左足首,右足首,左つま先,右つま先
  timeout 300 node "$here/threejs/mmd_run.mjs" "$miku" "$dance" "$T/wave_in.png" $feet $frames > "$T/bp.txt" || { echo "FAIL: the dance's page"; fail=1; }
  "$(dirname "$KIRE")/tests/fk_dump" "$T/wave.bvh" $frames | grep -E " (${feet//,/|}) " > "$T/bk.txt"
  res=$(join -j1 <(awk '{print $1":"$2, $3, $4, $5}' "$T/bk.txt" | sort) <(awk '{print $1":"$2, $3, $4, $5}' "$T/bp.txt" | sort) |
        awk '{d=sqrt(($2-$5*0.08)^2+($3-$6*0.08)^2+($4-$7*0.08)^2)*100; if (d>w) w=d; s+=d; n++} END {printf "%d %.2f %.2f", n, n ? s/n : 0, w}')
  read -r cnt mean worst <<< "$res"
  echo "wavefile on Miku as BVH: $cnt ankle and toe positions, $mean cm on average, at most $worst cm from the player's (after its IK)"
  [[ $cnt -gt 100 ]] && awk -v w="$worst" 'BEGIN { exit !(w < 1.0) }' || { echo "FAIL: the BVH's feet are not where MMD's IK puts them"; fail=1; }
fi
[[ $fail == 0 ]] && echo "${#models[@]} passed, 0 failed" || exit 1
