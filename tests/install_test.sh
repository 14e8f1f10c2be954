#!/usr/bin/env bash
# install_test.sh — Kire as others use it: `cmake --install` to a temporary
# prefix; the files in place (kire, libkire.so with its SONAME, libkire.a,
# kire.h, kire.pc, kire.1, the models); the shared library exports exactly
# kire.h's functions and variables; a program outside the tree built with
# `cc $(pkg-config --cflags --libs kire)` (shared, and --static) converts the
# demo clip with kire.h alone, the same BVH as the installed kire; Python's
# ctypes loads libkire.so (tests/ctypes_test.py); the prefix moved elsewhere
# still finds its models. Usage: install_test.sh BUILD_DIR
set -u
BUILD=$(realpath "$1")
SRC=$(cd "$(dirname "$0")/.." && pwd)
T=$(mktemp -d /tmp/kire-install-XXXXXX)
trap 'rm -rf "$T"' EXIT
pass=0; failn=0
check() { if eval "$2"; then pass=$((pass+1)); else echo "FAIL: $1"; failn=$((failn+1)); fi; }
P="$T/prefix"
cmake --install "$BUILD" --prefix "$P" > "$T/install.log" 2>&1 || { cat "$T/install.log"; echo "FAIL: cmake --install"; exit 1; }
for f in bin/kire lib/libkire.a lib/libkire.so include/kire.h lib/pkgconfig/kire.pc share/man/man1/kire.1 \
         share/kire/models/pose_detection.tflite share/kire/models/pose_landmark_full.tflite; do
  check "$f installed" "[ -e '$P/$f' ]"
done
check "no internal header installed" '[ "$(find "$P/include" -type f | wc -l)" = 1 ]'
check "versioned SONAME" 'readelf -d "$P/lib/libkire.so" | grep -q "SONAME.*libkire\.so\.0\.[0-9]"'
check "man page renders" 'man -l "$P/share/man/man1/kire.1" 2>/dev/null | grep -q "kire batch" || ! command -v man >/dev/null'

# Exports: exactly the functions and variables kire.h declares.
nm -D --defined-only "$P/lib/libkire.so" | awk '$2 ~ /[TDRB]/ {print $3}' | sort > "$T/exported"
sed -n 's/^KIRE_API [^(]*[ *]\(kire_[a-z0-9_]*\)[[(].*/\1/p' "$P/include/kire.h" | sort -u > "$T/declared"
check "libkire.so exports exactly kire.h's $(wc -l < "$T/declared") declarations ($(comm -3 "$T/exported" "$T/declared" | tr -d '\t' | tr '\n' ' '))" \
  'cmp -s "$T/exported" "$T/declared"'

# A program outside the tree, with pkg-config only.
export PKG_CONFIG_PATH="$P/lib/pkgconfig"
unset KIRE_MODEL_DIR
cp "$SRC/tests/external/convert_demo.c" "$T/"
check "pkg-config --modversion" '[ "$(pkg-config --modversion kire)" = "$("$P/bin/kire" --version | cut -d" " -f2)" ]'
check "built against the shared library" 'cc -std=c11 -Wall -Werror "$T/convert_demo.c" -o "$T/demo_shared" $(pkg-config --cflags --libs kire)'
# Static: libkire.a, its dependencies' shared libraries (Requires.private, Libs.private).
static_libs="$(pkg-config --libs $(pkg-config --print-requires-private kire)) $(sed -n 's/^Libs.private: //p' "$P/lib/pkgconfig/kire.pc")"
check "built against the static library" 'cc -std=c11 -Wall -Werror "$T/convert_demo.c" -o "$T/demo_static" $(pkg-config --cflags kire) \
  -L"$P/lib" -Wl,-Bstatic -lkire -Wl,-Bdynamic $static_libs'
check "the shared build links libkire.so" 'ldd "$T/demo_shared" | grep -q "libkire\.so\.0"'
"$P/bin/kire" render-demo -o "$T/demo.mp4" --seconds 2 || echo "FAIL: render-demo"
"$P/bin/kire" convert "$T/demo.mp4" -o "$T/cli.bvh" --strength 1.5 -q || echo "FAIL: installed kire convert"
check "the shared build converts the demo clip" 'LD_LIBRARY_PATH="$P/lib" "$T/demo_shared" "$T/demo.mp4" "$T/shared.bvh" 1.5'
check "its BVH equals kire convert's" 'cmp -s "$T/shared.bvh" "$T/cli.bvh"'
check "the static build does too" '"$T/demo_static" "$T/demo.mp4" "$T/static.bvh" 1.5 >/dev/null && cmp -s "$T/static.bvh" "$T/cli.bvh"'

# Python ctypes.
check "Python ctypes (tests/ctypes_test.py)" 'python3 "$SRC/tests/ctypes_test.py" "$P/lib/libkire.so" "$T/demo.mp4" "$T/cli.bvh" "$T"'

# A moved prefix still finds its models (beside the library and program).
mv "$P" "$T/moved"
check "a moved install finds its models" '"$T/moved/bin/kire" convert "$T/demo.mp4" -o "$T/moved.bvh" --strength 1.5 -q && cmp -s "$T/moved.bvh" "$T/cli.bvh"'
check "and so does its libkire.so" 'LD_LIBRARY_PATH="$T/moved/lib" "$T/demo_shared" "$T/demo.mp4" "$T/moved2.bvh" 1.5 >/dev/null'
check "pkg-config follows the moved prefix" 'PKG_CONFIG_PATH="$T/moved/lib/pkgconfig" pkg-config --cflags kire | grep -q "$T/moved"'
echo "install: $pass passed, $failn failed"
[ "$failn" = 0 ]
