#!/bin/bash
# run_consumer_test.sh BUILD_DIR SOURCE_DIR: installs BUILD_DIR into a scratch prefix, builds
# tests/install/consumer against it twice (CMake's find_package, then g++ with pkg-config),
# runs both on the bundled tentacle with a rig that translates every point, and checks what
# they print. The installed CLI runs too.
set -euo pipefail
build=$(cd "$1" && pwd)
source=$(cd "$2" && pwd)
work="$build/tests/tmp/install"
rm -rf "$work"
mkdir -p "$work"
prefix="$work/prefix"

cmake --install "$build" --prefix "$prefix" > "$work/install.log"
for path in bin/probedeform include/probedeform/probedeform.hpp include/probedeform/error.hpp; do
  [ -f "$prefix/$path" ] || { echo "not installed: $path"; exit 1; }
done
libdir=$(dirname "$(find "$prefix" -name 'libprobedeform.so' | head -1)")
[ -n "$libdir" ] || { echo "not installed: libprobedeform.so"; exit 1; }
# The installed headers include only the standard library and each other.
if grep -h '#include' "$prefix"/include/probedeform/*.hpp | grep -v '#include <[a-z_]*>' | grep -v '#include "probedeform/'; then
  echo "an installed header includes a file that is not installed"; exit 1
fi

cat > "$work/move.json" <<'JSON'
{ "version": 1, "probes": [
  { "name": "a", "rest": { "position": [0, 0, 0] },   "pose": { "translate": [0.5, -1.25, 2] } },
  { "name": "b", "rest": { "position": [0.4, 0, 3] }, "pose": { "translate": [0.5, -1.25, 2] } } ] }
JSON

check_run() {  # check_run PROGRAM BACKEND OUTPUT
  "$1" "$work/move.json" "$source/assets/tentacle.ply" "$3" "$2" 0.5 -1.25 2 > "$work/run.out"
  cat "$work/run.out"
  grep -q '^points: [1-9]' "$work/run.out"
  case "$2" in
    auto) grep -Eq '^backend: (vulkan|simd)' "$work/run.out" && grep -q '^probedeform: backend: ' "$work/run.out" ;;
    *) grep -q "^backend: $2" "$work/run.out" ;;
  esac
}

# CMake: find_package(probedeform) and probedeform::probedeform.
cmake -S "$source/tests/install/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$work/consumer-configure.log"
cmake --build "$work/consumer" > "$work/consumer-build.log"
check_run "$work/consumer/consumer" cpu "$work/cmake-cpu.ply"
check_run "$work/consumer/consumer" auto "$work/cmake-auto.vdb"

# pkg-config, and the compiler by hand.
flags=$(PKG_CONFIG_PATH="$libdir/pkgconfig" pkg-config --cflags --libs probedeform)
echo "pkg-config: $flags"
g++ -std=c++17 -O1 "$source/tests/install/consumer/main.cpp" $flags -Wl,-rpath,"$libdir" -o "$work/consumer-pc"
check_run "$work/consumer-pc" simd "$work/pc-simd.xyz"

# A failing rig is the library's error type, caught by the program.
if "$work/consumer-pc" "$work/nosuch.json" "$source/assets/tentacle.ply" "$work/x.ply" cpu 0 0 0 2> "$work/err.txt"; then
  echo "a missing rig did not fail"; exit 1
fi
grep -q '^probedeform: error: .*nosuch.json' "$work/err.txt"

# The installed command line.
"$prefix/bin/probedeform" deform "$work/move.json" "$source/assets/tentacle.ply" -o "$work/cli.ply" --backend cpu
echo "install test passed"
