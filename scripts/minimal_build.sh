#!/usr/bin/env bash
# The smallest configuration CI builds, the core on Eigen and TBB: no Vulkan (auto takes
# simd; --backend vulkan is one error), no OpenVDB (a .vdb file is one error naming it), no
# pictures (render is one error), no editor (edit is one error) and no CHOLMOD (the mesh
# deformer on Eigen's SimplicialLDLT). Only the command line, in a build folder of its own,
# then a PLY deformed with auto and each missing part's one line.
#
#   bash scripts/minimal_build.sh [BUILD_DIR]     (default: build/minimal)
set -euo pipefail
cd "$(dirname "$0")/.."
dir="${1:-build/minimal}"
# Unoptimised and without debug information: this build proves what compiles and what is
# refused, and -O0 compiles in about half the time of -O3 on CI's two cores.
cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG=-O0 \
  -DPROBEDEFORM_WITH_VULKAN=OFF -DPROBEDEFORM_WITH_OPENVDB=OFF -DPROBEDEFORM_WITH_RENDER=OFF \
  -DPROBEDEFORM_WITH_CHOLMOD=OFF -DPROBEDEFORM_WITH_EDITOR=OFF \
  -DPROBEDEFORM_BUILD_TESTS=OFF -DPROBEDEFORM_BUILD_BENCH=OFF > /dev/null
cmake --build "$dir" --target probedeform
exe="$dir/src/probedeform"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT

"$exe" deform assets/rigs/tentacle_swirl.json assets/tentacle.ply -o "$scratch/tentacle.ply" --frame 7 \
  2> "$scratch/log.txt"
[ -s "$scratch/tentacle.ply" ]
grep -q "^probedeform: backend: simd .*chosen by auto: no Vulkan device (this build has no Vulkan support" "$scratch/log.txt"

# refused COMMAND EXPECTED: COMMAND exits 2 with the one line EXPECTED on stderr.
refused() {
  local status=0
  eval "$1" 2> "$scratch/err.txt" || status=$?
  if [ "$status" -ne 2 ] || [ "$(cat "$scratch/err.txt")" != "$2" ]; then
    echo "minimal_build.sh: $1: status $status and: $(cat "$scratch/err.txt")" >&2
    exit 1
  fi
}
printf 'not read' > "$scratch/cache.vdb"
refused "\"$exe\" deform assets/rigs/tentacle_swirl.json \"$scratch/cache.vdb\" -o \"$scratch/out.vdb\"" \
  "probedeform: error: $scratch/cache.vdb: this build has no OpenVDB support (PROBEDEFORM_WITH_OPENVDB=OFF)"
[ ! -e "$scratch/out.vdb" ]
refused "\"$exe\" render assets/tentacle.ply -o \"$scratch/tentacle.png\"" \
  "probedeform: error: $scratch/tentacle.png: this build has no picture support (PROBEDEFORM_WITH_RENDER=OFF)"
[ ! -e "$scratch/tentacle.png" ]
refused "\"$exe\" deform assets/rigs/tentacle_swirl.json assets/tentacle.ply -o \"$scratch/gpu.ply\" --backend vulkan" \
  "probedeform: error: --backend vulkan: this build has no Vulkan support (PROBEDEFORM_WITH_VULKAN=OFF)"
refused "\"$exe\" edit assets/rigs/tentacle_swirl.json assets/tentacle.ply" \
  "probedeform: error: assets/rigs/tentacle_swirl.json: this build has no editor (PROBEDEFORM_WITH_EDITOR=OFF)"
echo "minimal build: $exe deforms PLY, and refuses Vulkan, .vdb, render and edit in one line each"
