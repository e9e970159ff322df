#!/usr/bin/env bash
# The GPU bundle (scripts/gpu_bundle.sh) built into a scratch folder runs on this machine
# with nothing but its own libraries: it is under 64 MiB; every library its programs load,
# apart from the C library, resolves inside it (so the system's copies on this machine
# hide nothing that a bare GPU machine lacks); the bundled C library and loader start
# its programs on their own; and `run.sh --smoke` under `env -i` on lavapipe exits 0,
# prints its sections in order and a summary line per aim, and passes its parity tests.
#
#   bash tests/bundle/bundle_test.sh SOURCE_DIR BUILD_DIR      (ctest: gpu_bundle)
#
# Exit 77 (ctest: skipped) where lavapipe's ICD is not installed.
set -euo pipefail

source_dir=$(cd "$1" && pwd)
build_dir=$(cd "$2" && pwd)
icd=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json
if [[ ! -f $icd ]]; then
  echo "bundle_test: $icd: lavapipe is not installed (Debian: mesa-vulkan-drivers); skipped"
  exit 77
fi
tmp=$(mktemp -d "${TMPDIR:-/tmp}/probedeform-bundle-test.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
bundle=$tmp/bundle
failures=0
fail() {
  echo "bundle_test: FAIL: $*"
  failures=$((failures + 1))
}

bash "$source_dir/scripts/gpu_bundle.sh" "$build_dir" "$bundle" >"$tmp/build.log" 2>&1 ||
  { cat "$tmp/build.log"; echo "bundle_test: FAIL: gpu_bundle.sh"; exit 1; }
bytes=$(du -sb "$bundle" | cut -f1)
echo "bundle_test: bundle of $bytes bytes"
[[ $bytes -lt $((64 * 1024 * 1024)) ]] || fail "the bundle is $bytes bytes, not under 64 MiB"
for f in run.sh bundle.txt bin/probedeform bin/bench_gpu_deform bin/gpu_device_report bin/probedeform_gpu_tests \
    lib/libvulkan.so.1 lib/glibc/ld-linux-x86-64.so.2 lib/glibc/libc.so.6 assets/rigs; do
  [[ -e $bundle/$f ]] || fail "$f is not in the bundle"
done

# The libraries as run.sh unpacks them, and what the dynamic linker makes of them.
lib=$tmp/lib
bash "$bundle/run.sh" --unpack "$lib" || fail "run.sh --unpack"
for f in "$bundle"/bin/* "$lib"/*.so*; do
  while read -r line; do
    name=${line%% *}
    case $name in
      libc.so.* | libm.so.* | libmvec.so.* | libpthread.so.* | libdl.so.* | librt.so.* | ld-linux* | linux-vdso*) continue ;;
    esac
    if [[ $line == *"not found"* ]]; then
      fail "$(basename "$f") needs $name, which is not in the bundle"
    elif [[ $line == *"=> /"* && $line != *"=> $lib/"* ]]; then
      fail "$(basename "$f") loads $name from outside the bundle: $line"
    fi
  done < <(env -i LD_LIBRARY_PATH="$lib" ldd "$f" | sed 's/^[[:space:]]*//')
done

# The bundled C library, as run.sh uses it on a machine whose own is older.
glibc=$lib/glibc
if ! env -i PATH=/usr/bin:/bin VK_ICD_FILENAMES="$icd" "$glibc/ld-linux-x86-64.so.2" \
    --library-path "$glibc:$lib" "$bundle/bin/probedeform" devices >"$tmp/glibc.log" 2>&1 ||
    ! grep -q llvmpipe "$tmp/glibc.log"; then
  fail "probedeform devices through the bundled C library: $(tail -3 "$tmp/glibc.log")"
fi

# The whole device check, small, on lavapipe, with a clean environment.
status=0
env -i PATH=/usr/bin:/bin VK_ICD_FILENAMES="$icd" LP_NUM_THREADS=2 \
  bash "$bundle/run.sh" --smoke --logs "$tmp/logs" >"$tmp/run.log" 2>&1 || status=$?
cat "$tmp/run.log"
[[ $status -eq 0 ]] || fail "run.sh --smoke exited $status"

# Each section, in the order the device check promises.
previous=0
for pattern in '^== 1\. Vulkan devices' '^0: llvmpipe' '^  heap 0: ' '^  resizable BAR: ' \
    '^  maxStorageBufferRange: [0-9]' '^  maxMemoryAllocationSize: [0-9]' \
    '^== The one-matrix floor on device-local memory' \
    '^  floor, device-local memory +[0-9.]+ ms +[0-9.]+ GB/s +[0-9.]+M points/s' \
    '^== The one-matrix floor across PCIe' '^  floor, host memory .* [0-9.]+ ms +[0-9.]+ GB/s +[0-9.]+M points/s' \
    '^  host -> device +[0-9.]+ ms' '^  device -> host +[0-9.]+ ms' '^== 6\. Parity tests' \
    '^\[  PASSED  \] [1-9][0-9]* test' '^== 7\. Deform rates' \
    '^   floors: device-local [0-9.]+M points/s \([0-9.]+ GB/s\), across PCIe [0-9.]+M points/s \([0-9.]+ GB/s\)$' \
    '^   bench/lie/probes:8/points:1000000 +[0-9.]+M +[0-9.]+M +[0-9.]+ ' \
    '^   bench/lie/probes:10000/points:1000000 +[0-9.]+M +[0-9.]+M +[0-9.]+ ' \
    '^   gpu/linear +- +[0-9.]+M +[0-9.]+ ' '^== 8\. Summary' \
    '^aim lie 8 probes >= 50% of the device-local floor, 1000000 points: [0-9.]+ of it: (met|missed)$' \
    '^aim 10,000 probes within 2x of 8, 1000000 points: [0-9.]+ of the 8-probe rate: (met|missed)$' \
    '^aim parity <= 1e-5 of the diagonal: [1-9][0-9]* tests passed \(exit 0\), largest deviation [0-9.e+-]+: met$'; do
  line=$(grep -nE -m1 -- "$pattern" "$tmp/run.log" | cut -d: -f1 || true)
  if [[ -z $line ]]; then
    fail "no line matching '$pattern'"
  elif [[ $line -le $previous ]]; then
    fail "'$pattern' (line $line) comes before what precedes it in the device check (line $previous)"
  else
    previous=$line
  fi
done
grep -q '^steps that failed' "$tmp/run.log" && fail "a step of run.sh failed"
# The assets are found from the bundle's own copy (PROBEDEFORM_ASSETS).
grep -q '^\[       OK \] GpuDeformerTest.BundledAssetsMatchCpu' "$tmp/logs/parity.log" ||
  fail "the bundled assets' parity test did not pass"

if [[ $failures -gt 0 ]]; then
  echo "bundle_test: $failures failure(s)"
  exit 1
fi
echo "bundle_test: passed"
