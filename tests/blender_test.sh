#!/usr/bin/env bash
# blender_test.sh — Kire's BVH opens in Blender's own BVH importer with its
# 21 bones, the frame rate and the hips at standing height, and every bone
# where Kire's own forward kinematics puts it (within 1 mm, at three frames),
# upright with the feet on the floor. Skipped (77) where Blender is not
# installed (it is large; `apt-get install blender`).
set -u
KIRE="$1"
FK="$(dirname "$KIRE")/tests/fk_dump"
command -v blender >/dev/null || { echo "blender not installed: skipped"; exit 77; }
T=$(mktemp -d /tmp/kire-blender-XXXXXX)
trap 'rm -rf "$T"' EXIT
"$KIRE" render-demo -o "$T/d.mp4" --seconds 2 --force && "$KIRE" convert "$T/d.mp4" -o "$T/d.bvh" -q || exit 1
here=$(cd "$(dirname "$0")" && pwd)
all=$(cd "$T" && timeout 300 blender -b --python "$here/blender_import_bvh.py" -- 0,20,45 "$T/d.bvh" 2>&1)
out=$(echo "$all" | grep BLENDER_BVH)
echo "$out"
# Blender's world is Z-up: (x, y, z)_Kire = (x, z, -y)_Blender.
echo "$all" | grep BLENDER_JOINT | awk '{print $2, $3, $4, $6, -$5}' | sort > "$T/blender.txt"
"$FK" "$T/d.bvh" 0 20 45 | sort > "$T/kire.txt"
n=$(wc -l < "$T/kire.txt")
worst=$(join -j1 <(awk '{print $1":"$2, $3, $4, $5}' "$T/kire.txt" | sort) <(awk '{print $1":"$2, $3, $4, $5}' "$T/blender.txt" | sort) |
        awk '{d=sqrt(($2-$5)^2+($3-$6)^2+($4-$7)^2); if (d>w) w=d; n++} END {printf "%d %.6f", n, w}')
echo "joints compared, largest distance (m): $worst (of $n)"
[[ ${worst%% *} == "$n" ]] && awk -v w="${worst##* }" 'BEGIN { exit !(w < 0.001) }' || { echo "FAIL: Blender's bones differ from Kire's FK"; exit 1; }
# Upright, feet on the floor: the lowest foot joint over the frames is within the ankle's height of Y = 0.
low=$(awk '$2 ~ /Foot$/ {print $4}' "$T/kire.txt" | sort -g | head -1)
awk -v y="$low" 'BEGIN { exit !(y > -0.02 && y < 0.15) }' || { echo "FAIL: lowest ankle at $low m"; exit 1; }
[[ "$out" == *"21 bones"* && "$out" == *"fps 30"* ]] || { echo "FAIL: Blender import"; exit 1; }
z=$(echo "$out" | sed -n 's/.*hips z \([0-9.-]*\).*/\1/p')
awk -v z="$z" 'BEGIN { exit !(z > 0.6 && z < 1.2) }' || { echo "FAIL: hips at $z m"; exit 1; }
echo "1 passed, 0 failed"
