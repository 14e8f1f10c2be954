#!/usr/bin/env bash
# blender_addon_test.sh — the Blender add-on as a user meets it: installed
# from its zip in headless Blender, File > Import > Video as Motion (Kire)
# on the demo clip. Through libkire (ctypes) and through the kire program
# (library missing), the armature's bones are where Kire's own forward
# kinematics of `kire convert` with the same strength puts them, within
# 1 mm at sampled frames. Onto the shared Mixamo character (Xbot), the
# upper arms, forearms, thighs and shins point as Kire's do, within 10°.
# Skipped (77) where Blender is not installed.
# Usage: blender_addon_test.sh KIRE LIBKIRE.so
set -u
KIRE=$(realpath "$1"); LIB=$(realpath "$2")
FK="$(dirname "$KIRE")/tests/fk_dump"
SRC=$(cd "$(dirname "$0")/.." && pwd)
command -v blender >/dev/null || { echo "blender not installed: skipped"; exit 77; }
T=$(mktemp -d /tmp/kire-addon-XXXXXX)
trap 'rm -rf "$T"' EXIT
export BLENDER_USER_SCRIPTS="$T/scripts" BLENDER_USER_CONFIG="$T/config"
pass=0; failn=0
check() { if eval "$2"; then pass=$((pass+1)); else echo "FAIL: $1"; failn=$((failn+1)); fi; }
"$SRC/scripts/blender_addon_zip.sh" "$T/kire_blender.zip" >/dev/null || exit 1
"$SRC/scripts/blender_addon_zip.sh" "$T/kire_bundled.zip" "$LIB" >/dev/null || exit 1
"$KIRE" render-demo -o "$T/d.mp4" --seconds 2 -q && "$KIRE" convert "$T/d.mp4" -o "$T/d.bvh" --strength 1.5 -q || exit 1
"$FK" "$T/d.bvh" 0 20 45 | sort > "$T/kire.txt"
FRAMES=0,20,45

# Largest distance (m) between Blender's bone heads (Z up: (x, y, z)_Kire = (x, z, -y)_Blender) and Kire's FK.
compare() {
  grep KIRE_BONE "$1" | awk '{print $2":"$3, $4, $6, -$5}' | sort > "$1.heads"
  join -j1 <(awk '{print $1":"$2, $3, $4, $5}' "$T/kire.txt" | sort) "$1.heads" |
    awk '{d=sqrt(($2-$5)^2+($3-$6)^2+($4-$7)^2); if (d>w) w=d; n++} END {printf "%d %.6f", n, w}'
}
n=$(wc -l < "$T/kire.txt")
for how in library program bundled; do
  zip="$T/kire_blender.zip"
  case $how in
    library) env=(KIRE_LIBRARY="$LIB") ;;
    program) env=(KIRE_LIBRARY=/nonexistent/libkire.so KIRE_BIN="$KIRE") ;;
    bundled) env=(-u KIRE_LIBRARY -u KIRE_BIN PATH=/usr/bin:/bin); zip="$T/kire_bundled.zip" ;;  # the zip's own libkire and models
  esac
  (cd "$T" && env "${env[@]}" timeout 300 blender -b --python "$SRC/tests/blender_addon.py" -- "$zip" "$T/d.mp4" 1.5 $FRAMES) \
    > "$T/$how.log" 2>&1
  echo "$how: $(grep -m1 'KIRE_ADDON backend' "$T/$how.log")"
  check "the add-on ran through the $how ($(grep -m1 'KIRE_ADDON result' "$T/$how.log"))" 'grep -q "KIRE_ADDON result {.FINISHED.}" "$T/$how.log"'
  check "an armature of 21 bones at 30 fps ($how)" 'grep -q "bones 21 .*fps 30" "$T/$how.log"'
  w=$(compare "$T/$how.log")
  echo "$how: $w (joints compared, largest distance from Kire's FK in m)"
  check "every bone within 1 mm of Kire's FK ($how: $w of $n)" '[ "${w%% *}" = "$n" ] && awk -v w="${w##* }" "BEGIN { exit !(w < 0.001) }"'
done

# Onto a Mixamo character: limb directions as Kire's.
XBOT="$SRC/../shared/data/characters/Xbot.glb"
if [[ -f "$XBOT" ]]; then
  (cd "$T" && KIRE_LIBRARY="$LIB" timeout 300 blender -b --python "$SRC/tests/blender_addon.py" -- "$T/kire_blender.zip" "$T/d.mp4" 1.5 $FRAMES "$XBOT") \
    > "$T/xbot.log" 2>&1
  check "the add-on put the motion on Xbot ($(grep -m1 'KIRE_ADDON result' "$T/xbot.log"))" 'grep -q "KIRE_ADDON result {.FINISHED.}" "$T/xbot.log"'
  # Kire's bone directions (child joint - joint) and Xbot's (tail - head), in Kire's axes.
  worst=$(python3 - "$T/kire.txt" "$T/xbot.log" <<'PY'
import math, sys
kire = {}
for line in open(sys.argv[1]):
    f, name, x, y, z = line.split()
    kire[(int(f), name)] = (float(x), float(y), float(z))
chains = {"LeftArm": "LeftForeArm", "LeftForeArm": "LeftHand", "RightArm": "RightForeArm", "RightForeArm": "RightHand",
          "LeftUpLeg": "LeftLeg", "LeftLeg": "LeftFoot", "RightUpLeg": "RightLeg", "RightLeg": "RightFoot"}
worst, n = 0.0, 0
for line in open(sys.argv[2]):
    if not line.startswith("KIRE_BONE"): continue
    _, f, name, hx, hy, hz, tx, ty, tz = line.split()
    plain = name.split(":")[-1]
    if plain not in chains: continue
    f = int(f)
    a, b = kire[(f, plain)], kire[(f, chains[plain])]
    d1 = [b[i] - a[i] for i in range(3)]
    d2 = [float(tx) - float(hx), float(tz) - float(hz), -(float(ty) - float(hy))]
    c = sum(p * q for p, q in zip(d1, d2)) / (math.sqrt(sum(p * p for p in d1)) * math.sqrt(sum(q * q for q in d2)))
    worst = max(worst, math.degrees(math.acos(max(-1.0, min(1.0, c)))))
    n += 1
print("%d %.2f" % (n, worst))
PY
)
  echo "Xbot: $worst (limb bones compared, largest angle from Kire's in degrees)"
  check "Xbot's limbs point as Kire's within 10° ($worst)" '[ "${worst%% *}" = 24 ] && awk -v w="${worst##* }" "BEGIN { exit !(w < 10) }"'
else
  echo "Xbot.glb not in ../shared/data/characters: the retarget check is skipped"
fi
echo "blender add-on: $pass passed, $failn failed"
[ "$failn" = 0 ]
