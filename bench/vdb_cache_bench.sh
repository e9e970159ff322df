#!/usr/bin/env bash
# The end-to-end VDB benchmark: `probedeform deform` on a point cache with P
# (fxpt16), v, id and Cd, 8 probes, split into read / deform / move / write (on the default
# backend, and on vulkan and cpu), beside
# OpenVDB AX (`vdb_ax --opt O3`) running the same weights and a plain linear blend on the
# same file, in the same session.
#
#   bash bench/vdb_cache_bench.sh [build-dir] [points]     (defaults: build, 10000000)
#
# Needs `cmake --build BUILD --target probedeform make_vdb_cache`. The cache, the rig and
# the AX program are generated once per point count into BUILD/bench/vdb_cache/POINTS/
# (bench/make_vdb_cache.cpp). Every configuration runs kRepeats times and the fastest run
# (wall clock) is kept: other tenants of a shared machine only ever slow a run down. The
# default backend and AX run in turn, kPairedRounds times, and each round's ratio is printed.
# Prints a table and writes it as CSV to bench/results/vdb_cache.csv (or $VDB_CACHE_CSV); finally compares the
# AX output with ours in linear mode (`probedeform compare`, points matched by id).
set -euo pipefail

readonly kRepeats=2
readonly kPairedRounds=3  # default backend, then AX, this many times
readonly kLavapipeThreads=2  # lavapipe's worker threads: one per core of the 2-core build machine

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$(realpath -m "${1:-$repo/build}")
points=${2:-10000000}
probedeform=$build/src/probedeform
make_cache=$build/bench/make_vdb_cache
scratch=$build/bench/vdb_cache/$points
csv=${VDB_CACHE_CSV:-$repo/bench/results/vdb_cache.csv}  # the scaling study writes its own

die() { echo "vdb_cache_bench: error: $*" >&2; exit 2; }
[[ $points =~ ^[1-9][0-9]*$ ]] || die "points: expected a positive integer, got '$points'"
for tool in "$probedeform" "$make_cache"; do
  [[ -x $tool ]] || die "$tool: not built (cmake --build $build --target probedeform make_vdb_cache)"
done
[[ -x /usr/bin/time ]] || die "/usr/bin/time: missing (apt-get install time)"

mkdir -p "$scratch" "$(dirname "$csv")"
if [[ ! -f $scratch/cache.vdb || ! -f $scratch/rig.json || ! -f $scratch/linear_blend.ax ]]; then
  echo "vdb_cache_bench: generating $points points into $scratch"
  "$make_cache" --points "$points" --out "$scratch"
fi
cache=$scratch/cache.vdb

echo "vdb_cache_bench: machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1)"
echo "vdb_cache_bench: cache: $cache ($(du -h "$cache" | cut -f1)), $kRepeats runs each ($kPairedRounds for lie-default and AX, in turn), fastest kept"

# One timed run: `run_timed LOG COMMAND...` runs COMMAND under /usr/bin/time -v with its
# stderr (and time's report) in LOG; prints "WALL_SECONDS PEAK_KIB".
run_timed() {
  local log=$1; shift
  if ! /usr/bin/time -v "$@" >"$log.out" 2>"$log"; then
    echo "vdb_cache_bench: error: failed: $*" >&2
    tail -n 20 "$log" >&2
    exit 1
  fi
  # "Elapsed (wall clock) time (h:mm:ss or m:ss): 0:04.12"
  local wall rss
  wall=$(sed -n 's/.*Elapsed (wall clock) time[^:]*: *//p' "$log" |
         awk -F: '{ s = 0; for (i = 1; i <= NF; ++i) s = s * 60 + $i; printf "%.3f", s }')
  rss=$(sed -n 's/.*Maximum resident set size (kbytes): *//p' "$log")
  echo "$wall $rss"
}

# "probedeform: stats: frame 1: read 1.300 s, deform 0.210 s, move 1.400 s, write 0.250 s"
# -> "1.300 0.210 1.400 0.250".
stage_seconds() {
  sed -n 's/.*stats: frame [^:]*: read \([0-9.]*\) s, deform \([0-9.]*\) s, move \([0-9.]*\) s, write \([0-9.]*\) s.*/\1 \2 \3 \4/p' "$1" | tail -1
}

# vdb_ax -v's timings ("[INFO] | 287.1ms" after "Compilation successful", and so on) ->
# "READ COMPILE EXECUTE WRITE" seconds, in the table's read/deform/move/write columns: AX
# runs its kernel and its movePoints in one step, which we put under move, and compiles
# under deform.
ax_stage_seconds() {
  awk '
    function seconds(line) {
      if (match(line, /[0-9.]+(ms|s)$/) == 0) return "-"
      value = substr(line, RSTART, RLENGTH)
      return value ~ /ms$/ ? sprintf("%.3f", value / 1000) : sprintf("%.3f", value + 0)
    }
    /Reading VDB data/        { stage = "read"; next }
    /Compilation successful/  { stage = "compile"; next }
    /Execution success/       { stage = "execute"; next }
    /Writing results/         { stage = "write"; sub(/.*Writing results/, "") }
    stage != "" && /\| .*[0-9.]+m?s$/ { t[stage] = seconds($0); stage = "" }
    END { printf "%s %s %s %s\n", t["read"], t["compile"], t["execute"], t["write"] }' "$@"
}

declare -A wall rss stages
runs=()

# `keep_fastest NAME WALL KIB STAGES`: keeps this run of NAME if it is its fastest so far.
keep_fastest() {
  local name=$1 seconds=$2 kib=$3 split=$4
  if [[ -z ${wall[$name]:-} ]] || awk -v a="$seconds" -v b="${wall[$name]}" 'BEGIN { exit !(a < b) }'; then
    wall[$name]=$seconds
    rss[$name]=$kib
    stages[$name]=$split
  fi
}

# `run_ours NAME BACKEND BLEND R`: one deform (run R), kept if it is NAME's fastest; its
# output is NAME.vdb. BACKEND "default" passes no --backend (auto: a GPU if there is one,
# else simd). Sets last_seconds.
run_ours() {
  local name=$1 backend=$2 blend=$3 r=$4 log seconds kib
  local choice=(--backend "$backend")
  [[ $backend == default ]] && choice=()
  log=$scratch/$name.$r.log
  rm -f "$scratch/$name.vdb"
  read -r seconds kib < <(run_timed "$log" "$probedeform" deform "$scratch/rig.json" "$cache" \
                            -o "$scratch/$name.vdb" "${choice[@]}" --blend "$blend" --stats) ||
    exit 1  # run_timed said why
  echo "  $name run $r: $seconds s ($(sed -n 's/^probedeform: deformed //p' "$log"))"
  keep_fastest "$name" "$seconds" "$kib" "$(stage_seconds "$log")"
  last_seconds=$seconds
}

# `run_ax R`: one vdb_ax run, kept if it is AX's fastest; sets last_seconds.
run_ax() {
  local r=$1 log=$scratch/ax.$1.log seconds kib
  rm -f "$scratch/ax.vdb"
  # Debian's vdb_ax 10.0.1 aborts on a delay-loaded cache of 200k points and more
  # (AttributeArray.h:779: Assertion `validData()' failed, in execute): read it whole.
  read -r seconds kib < <(OPENVDB_DISABLE_DELAYED_LOAD=1 run_timed "$log" vdb_ax -v --opt O3 -i "$cache" \
                            -f "$scratch/linear_blend.ax" -o "$scratch/ax.vdb") || exit 1
  echo "  ax run $r: $seconds s"
  keep_fastest ax "$seconds" "$kib" "$(ax_stage_seconds "$log" "$log.out")"
  last_seconds=$seconds
}

export LP_NUM_THREADS=$kLavapipeThreads
have_ax=0
if command -v vdb_ax >/dev/null; then
  have_ax=1
else
  echo "vdb_cache_bench: vdb_ax not installed (apt-get install libopenvdb-ax-tools): AX skipped"
fi

# The default backend and AX back to back, kPairedRounds times: on a shared machine the
# load changes from minute to minute, so each round's ratio is the fair one.
ratios=()
for ((r = 1; r <= kPairedRounds; ++r)); do
  run_ours lie-default default lie "$r"
  ours=$last_seconds
  if ((have_ax)); then
    run_ax "$r"
    ratios+=("$(awk -v a="$ours" -v b="$last_seconds" 'BEGIN { printf "%.2f", a / b }')")
  fi
done
runs+=(lie-default)
for config in "lie-vulkan vulkan lie" "lie-cpu cpu lie" "linear-vulkan vulkan linear" "linear-cpu cpu linear"; do
  read -r name backend blend <<<"$config"
  for ((r = 1; r <= kRepeats; ++r)); do run_ours "$name" "$backend" "$blend" "$r"; done
  runs+=("$name")
done
((have_ax)) && runs+=(ax)

# The table, and the same rows as CSV. "vs AX" is AX's seconds over the run's: above 1, the
# run is that many times faster than AX.
echo "run,points,seconds,points_per_s,read_s,deform_s,move_s,write_s,peak_gib,vs_ax" >"$csv"
printf '\n%-14s %8s %9s %7s %7s %7s %7s %9s %6s\n' run seconds points/s read deform move write "peak GiB" "vs AX"
for name in "${runs[@]}"; do
  read -r s_read s_deform s_move s_write <<<"${stages[$name]}"
  read -r seconds rate peak vs_ax < <(awk -v n="$points" -v w="${wall[$name]}" -v kib="${rss[$name]}" \
      -v ax="${wall[ax]:-}" 'BEGIN { printf "%.3f %.0f %.2f %s\n", w, n / w, kib / 1048576,
                                      ax == "" ? "-" : sprintf("%.2f", ax / w) }')
  printf '%-14s %8s %8.2fM %7s %7s %7s %7s %9s %6s\n' "$name" "$seconds" "$(awk -v r="$rate" 'BEGIN { print r / 1e6 }')" \
    "$s_read" "$s_deform" "$s_move" "$s_write" "$peak" "$vs_ax"
  echo "$name,$points,$seconds,$rate,$s_read,$s_deform,$s_move,$s_write,$peak,$vs_ax" >>"$csv"
done
echo "seconds, points/s, peak memory: the whole process (/usr/bin/time -v); read/deform/move/write: --stats"
if ((have_ax)); then
  echo "ax: vdb_ax -v's own timings: read, deform = LLVM compile, move = kernel + movePoints, write"
fi
echo "vdb_cache_bench: wrote $csv"

if ((have_ax)); then
  echo "vdb_cache_bench: lie-default's seconds over AX's, round by round: ${ratios[*]}" \
       "(range $(printf '%s\n' "${ratios[@]}" | sort -n | head -1)-$(printf '%s\n' "${ratios[@]}" | sort -n | tail -1))"
  echo "vdb_cache_bench: AX against linear-cpu (same weights and blend, float vs double):"
  "$probedeform" compare "$scratch/linear-cpu.vdb" "$scratch/ax.vdb" || true
fi
