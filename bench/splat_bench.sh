#!/usr/bin/env bash
# The Gaussian-splat benchmark: a seeded SH-degree-3 splat PLY (bench/make_splats.cpp)
# deformed end to end by `probedeform deform` on each CPU backend, beside a plain read and
# write of the same file (`probedeform convert` PLY to PLY), best of three runs each.
# Prints splats per second, the ratio of each run's time to the plain read and write, the
# deform stage's own time and rate (from --stats: everything between reading the file and
# writing it), and the CPU seconds (user + sys) of the best run: on a machine shared with
# other work, wall time shows it first. The load average at the start is printed too.
#
#   bash bench/splat_bench.sh [BUILD_DIR] [SPLATS]      (defaults: build 3000000)
#   BACKENDS="simd cpu vulkan" bash bench/splat_bench.sh  (default: simd cpu)
set -euo pipefail
build=${1:-build}
splats=${2:-3000000}
backends=${BACKENDS:-simd cpu}
dir="$build/bench/splats/$splats"
exe="$build/src/probedeform"
[ -f "$dir/splats.ply" ] || "$build/bench/make_splats" --splats "$splats" --out "$dir" >/dev/null

calc() { awk "BEGIN { printf \"%.3f\", $1 }"; }

# The best wall seconds of three runs of "$@" in $best, that run's CPU seconds in $cpu and
# its stderr in $dir/stderr.txt.
best_of_three() {
  best=""
  for _ in 1 2 3; do
    local start end seconds
    start=$(date +%s.%N)
    /usr/bin/time -f "%U %S" -o "$dir/time.txt" "$@" >/dev/null 2>"$dir/run.txt"
    end=$(date +%s.%N)
    seconds=$(calc "$end - $start")
    if [ -z "$best" ] || [ "$(calc "$seconds < $best")" = "1.000" ]; then
      best=$seconds
      cpu=$(awk '{ printf "%.2f", $1 + $2 }' "$dir/time.txt")
      cp "$dir/run.txt" "$dir/stderr.txt"
    fi
  done
}

echo "$splats splats, SH degree 3, $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
best_of_three "$exe" convert "$dir/splats.ply" "$dir/copy.ply"
copy=$best
printf '%-26s %7s s  %6sM splats/s  cpu %s s\n' "read + write (convert)" "$copy" "$(calc "$splats / $copy / 1e6")" "$cpu"
for backend in $backends; do
  best_of_three "$exe" deform "$dir/rig.json" "$dir/splats.ply" -o "$dir/out.ply" --backend "$backend" --stats
  deform=$(sed -n 's/.*deform \([0-9.]*\) s.*/\1/p' "$dir/stderr.txt" | head -1)
  printf '%-26s %7s s  %6sM splats/s  cpu %s s  %sx the read + write; deform stage %s s, %sM splats/s\n' \
    "deform --backend $backend" "$best" "$(calc "$splats / $best / 1e6")" "$cpu" "$(calc "$best / $copy")" \
    "$deform" "$(calc "$splats / $deform / 1e6")"
done
