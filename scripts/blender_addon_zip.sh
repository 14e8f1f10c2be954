#!/usr/bin/env bash
# blender_addon_zip.sh — packs the Blender add-on (blender/kire_import) as a
# zip for Edit > Preferences > Add-ons > Install. With a LIBKIRE.so it is
# bundled inside (kire_import/lib/) with the BlazePose models
# (kire_import/share/kire/models/, where the library looks beside itself),
# so the add-on needs only the libraries libkire itself links (FFmpeg,
# XNNPACK: Debian packages); without, the add-on finds libkire or the kire
# program on the system.
# Usage: scripts/blender_addon_zip.sh OUT.zip [LIBKIRE.so]
set -euo pipefail
out=$(realpath -m "$1")
src="$(cd "$(dirname "$0")/.." && pwd)/blender"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/kire_import"
cp "$src"/kire_import/*.py "$tmp/kire_import/"
if [[ -n "${2:-}" ]]; then
  mkdir -p "$tmp/kire_import/lib"
  cp -L "$2" "$tmp/kire_import/lib/libkire.so"
  models="$(cd "$(dirname "$0")/.." && pwd)/models"
  mkdir -p "$tmp/kire_import/share/kire/models"
  cp "$models"/*.tflite "$tmp/kire_import/share/kire/models/"
fi
rm -f "$out.part"
(cd "$tmp" && python3 -c "import shutil,sys; shutil.make_archive(sys.argv[1], 'zip', '.', 'kire_import')" "$out.part")
mv "$out.part.zip" "$out"
echo "$out"
