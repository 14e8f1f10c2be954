#!/usr/bin/env bash
# vmd_js_test.sh — Kire's VMD read by two independent VMD readers (npm
# `mmd-parser`, three.js's, and babylon-mmd's strict VmdData, which checks
# all six sections and reports any leftover byte): with leg IK and with FK
# legs, on the built-in standard model and, when present, the shared MMD
# models (test_mmd checks the shared dances come back byte for byte). Skipped (77) where
# node or the npm packages are absent (`scripts/setup.sh --tests`).
set -u
KIRE="$1"
SHARED="${KIRE_SHARED_DATA:-$2}"
here=$(cd "$(dirname "$0")" && pwd)
command -v node >/dev/null && [[ -d "$here/threejs/node_modules/mmd-parser" && -d "$here/threejs/node_modules/babylon-mmd" ]] ||
  { echo "node or tests/threejs/node_modules (mmd-parser, babylon-mmd) missing: skipped"; exit 77; }
T=$(mktemp -d /tmp/kire-vmdjs-XXXXXX)
trap 'rm -rf "$T"' EXIT
fail=0
"$KIRE" render-demo -o "$T/d.mp4" --seconds 2 --truth-bvh "$T/d.bvh" >/dev/null 2>&1 || { echo "FAIL: render-demo"; exit 1; }
"$KIRE" convert "$T/d.bvh" -o "$T/ik.vmd" -q || fail=1
"$KIRE" convert "$T/d.bvh" -o "$T/fk.vmd" --fk-legs -q || fail=1
files=("$T/ik.vmd" "$T/fk.vmd")
for m in mmd/models/miku_v2/miku_v2.pmd mmd/models/gene/Gene_light.pmx; do
  [[ -f "$SHARED/$m" ]] || continue
  out="$T/$(basename "$m").vmd"
  "$KIRE" convert "$T/d.bvh" -o "$out" --pmx "$SHARED/$m" -q || fail=1
  files+=("$out")
done
node "$here/threejs/vmd_check.mjs" "${files[@]}" > "$T/out.txt" 2>&1 || fail=1
cut -d" " -f1-5 "$T/out.txt"
# Leg IK: 足ＩＫ keyed, no property key; FK legs: no 足ＩＫ keys, one property key (IK off).
grep -q "^$T/ik.vmd [0-9]* 0 0 0 .*左足ＩＫ" "$T/out.txt" || { echo "FAIL: ik.vmd lacks 足ＩＫ keys"; fail=1; }
grep "^$T/fk.vmd " "$T/out.txt" | grep -q " 1 .*センター" && ! grep "^$T/fk.vmd " "$T/out.txt" | grep -q "足ＩＫ" ||
  { echo "FAIL: fk.vmd should have FK legs and one property key"; fail=1; }
grep -q FAIL "$T/out.txt" && fail=1
[[ $fail == 0 ]] && echo "${#files[@]} passed, 0 failed" || exit 1
