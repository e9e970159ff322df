#!/usr/bin/env bash
# The scaling study: `probedeform bench --json` against the points
# and against the probes, for every backend this machine has, with the limits and the
# OpenVDB AX peer in the same run; one CSV and one picture.
#
#   bash bench/scaling_study.sh [build-dir]          (default: build)
#
# Needs `cmake --build BUILD --target probedeform bench_plot_scaling` (and make_vdb_cache
# for the AX peer), and jq. Writes bench/results/scaling.csv and bench/results/scaling.png,
# and prints the CSV's main rows as a Markdown table. SCALING_PEER_POINTS sets the peer's
# cloud (default 1e7); SCALING_QUICK=1 checks the script itself in a minute or two, on small
# clouds, into BUILD/bench/scaling/quick.{csv,png}.
#
# The sweeps, all on the uniform box, lie blend:
#   points   N = 1e4 .. 1e8 at 8 probes, inverse weights; I/O (binary PLY written and read
#            back) up to 1e7, none at 1e8 (2.4 GB of doubles a buffer)
#   probes   M = 1 .. 10,000 at 1e6 points: cutoff weights (the probe grid; about 8 probes
#            reach a point whatever M) and inverse weights, whose cost grows with M: capped
#            at N·M <= kInverseWork (1e8), so 1000 probes take 1e5 points and 10,000 take 1e4;
#            cutoff at N·M <= kCutoffWork (1e9: 10,000 probes take 1e5 points), for the
#            backends that have no probe grid
#   cloud    each cloud shape at 1e6 points, 1000 probes, cutoff weights (not plotted)
#   limit    the one-matrix floor and the float3-copy roofline of every CPU run of `points`
#   peer     vdb_ax's 8-probe linear blend on a .vdb of kPeerPoints points, beside our own
#            `deform --backend cpu --blend linear` of it (bench/vdb_cache_bench.sh; both
#            file to file, so not comparable with the deform-only rows)
# Backends: cpu, vulkan (lavapipe with LP_NUM_THREADS=2) and simd, each where
# `probedeform bench --backend B` runs. Repeats (the fastest kept) fall with the size so the
# whole study takes about 10 minutes on the 2-core build machine; a run past kRunTimeout
# seconds is left out, said on stderr.
set -euo pipefail

readonly kRunTimeout=240
readonly kInverseWork=100000000  # points x probes of the inverse-weight probe sweep
readonly kCutoffWork=1000000000  # the same for cutoff: a backend without a probe grid pays M a point
readonly kPeerPoints=${SCALING_PEER_POINTS:-10000000}
export LP_NUM_THREADS=2  # lavapipe's worker threads: one per core of the 2-core build machine

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$(realpath -m "${1:-$repo/build}")
probedeform=$build/src/probedeform
plot=$build/bench/bench_plot_scaling
scratch=$build/bench/scaling
csv=$repo/bench/results/scaling.csv
png=$repo/bench/results/scaling.png
point_counts=(10000 100000 1000000 10000000 100000000)
probe_counts=(1 10 100 1000 10000)
probe_sweep_points=1000000
peer_points=$kPeerPoints
if [[ ${SCALING_QUICK:-0} == 1 ]]; then  # a check of the script itself, in a minute, into BUILD
  csv=$scratch/quick.csv png=$scratch/quick.png
  point_counts=(10000 100000) probe_counts=(1 10 100) probe_sweep_points=100000 peer_points=100000
fi
start_seconds=$SECONDS

die() { echo "scaling_study: error: $*" >&2; exit 2; }
for tool in "$probedeform" "$plot"; do
  [[ -x $tool ]] || die "$tool: not built (cmake --build $build --target probedeform bench_plot_scaling)"
done
command -v jq >/dev/null || die "jq: missing (apt-get install jq)"
mkdir -p "$scratch" "$(dirname "$csv")"

repeats_for() {  # fewer repeats for bigger clouds: each run of 1e8 points takes seconds
  local n=$1
  if ((n >= 100000000)); then echo 1; elif ((n >= 10000000)); then echo 2; else echo 3; fi
}

backends=()
for backend in cpu vulkan simd; do
  if "$probedeform" bench --backend "$backend" --points 1000 --repeats 1 --io none --json >"$scratch/probe.json" 2>"$scratch/probe.err"; then
    backends+=("$backend")
  else
    echo "scaling_study: --backend $backend: not available here ($(head -1 "$scratch/probe.err"))" >&2
  fi
done
((${#backends[@]} > 0)) || die "no backend runs"
# The machine, once, without commas (the CSV's fields hold none).
machine=$(jq -r '.machine | "\(.cpu); \(.hardware_threads) hardware threads; \(.memory_bytes / 1073741824 * 10 | round / 10) GiB; \(.build_type)"' \
          "$scratch/probe.json" | tr ',' ';')
if "$probedeform" bench --backend vulkan --points 1000 --repeats 1 --io none --json >"$scratch/probe.json" 2>/dev/null; then
  machine+="; Vulkan: $(jq -r '"\(.machine.vulkan_device) (\(.machine.vulkan_driver))"' "$scratch/probe.json" | tr ',' ';')"
fi
echo "scaling_study: machine: $machine"
echo "scaling_study: backends: ${backends[*]}"

columns="sweep,backend,cloud,blend,weights,points,probes,repeats,seconds,points_per_second,weights_s,copy_in_s,dispatch_s,copy_out_s,io_s,total_s,floor_points_per_second,roofline_gb_per_s,machine"
echo "$columns" >"$csv"

# `bench SWEEP BACKEND POINTS PROBES WEIGHTS CLOUD IO`: one `probedeform bench --json`, as
# a CSV row (and, for the CPU's points sweep, the limits' rows).
bench() {
  local sweep=$1 backend=$2 points=$3 probes=$4 weights=$5 cloud=$6 io=$7
  local json=$scratch/run.json repeats
  repeats=$(repeats_for "$points")
  if ! timeout "$kRunTimeout" "$probedeform" bench --json --backend "$backend" --points "$points" --probes "$probes" \
         --weights "$weights" --cloud "$cloud" --io "$io" --repeats "$repeats" >"$json" 2>"$scratch/run.err"; then
    echo "scaling_study: left out: $backend $points points $probes probes $weights ($(tail -1 "$scratch/run.err"))" >&2
    return 0
  fi
  jq -r --arg sweep "$sweep" --arg machine "$machine" '
    [$sweep, .backend, .cloud, .blend, .weights, .points, .probes, .repeats, .seconds, .points_per_second,
     .phases.weights.seconds, (.phases.copy_in.seconds // ""), .phases.dispatch.seconds,
     (.phases.copy_out.seconds // ""), (.phases.io.seconds // ""), .phases.total.seconds,
     .limits.floor.points_per_second, (.limits.copy.bytes_per_second / 1e9), $machine]
    | map(tostring) | join(",")' "$json" >>"$csv"
  if [[ $sweep == points && $backend == vulkan ]]; then
    jq -r --arg machine "$machine" 'select(.limits.device_floor != null) |
      ["limit", "device-floor", .cloud, "affine", "-", .points, 1, .repeats, .limits.device_floor.seconds,
       .limits.device_floor.points_per_second, "", "", "", "", "", "", "", "", $machine] | map(tostring) | join(",")' \
      "$json" >>"$csv"
  fi
  if [[ $sweep == points && $backend == cpu ]]; then
    jq -r --arg machine "$machine" '
      (["limit", "floor", .cloud, "affine", "-", .points, 1, .repeats, .limits.floor.seconds,
        .limits.floor.points_per_second, "", "", "", "", "", "", "", "", $machine] | map(tostring) | join(",")),
      (["limit", "roofline", .cloud, "float3 copy", "-", .points, 0, .repeats, .limits.copy.seconds,
        .limits.copy.points_per_second, "", "", "", "", "", "", "", (.limits.copy.bytes_per_second / 1e9),
        $machine] | map(tostring) | join(","))' "$json" >>"$csv"
  fi
  printf 'scaling_study: %-6s %-6s %9s points %5s probes %-7s %-9s %8.3f s  %s points/s\n' "$sweep" "$backend" \
    "$points" "$probes" "$weights" "$cloud" "$(jq .seconds "$json")" \
    "$(jq -r '.points_per_second | if . >= 1e6 then "\(. / 1e4 | round / 100)M" else "\(. / 10 | round / 100)k" end' "$json")"
}

for backend in "${backends[@]}"; do
  for points in "${point_counts[@]}"; do
    io=ply
    ((points < 100000000)) || io=none
    bench points "$backend" "$points" 8 inverse uniform "$io"
  done
done
for backend in "${backends[@]}"; do
  for probes in "${probe_counts[@]}"; do
    points=$((kCutoffWork / probes))
    ((points <= probe_sweep_points)) || points=$probe_sweep_points
    bench probes "$backend" "$points" "$probes" cutoff uniform none
    points=$((kInverseWork / probes))
    ((points <= probe_sweep_points)) || points=$probe_sweep_points
    bench probes "$backend" "$points" "$probes" inverse uniform none
  done
done
for backend in "${backends[@]}"; do
  for cloud in uniform sphere clustered; do
    bench cloud "$backend" "$probe_sweep_points" 1000 cutoff "$cloud" none
  done
done

# The peer: OpenVDB AX and our deform on the same .vdb (bench/vdb_cache_bench.sh), rows
# "ax" and "linear-cpu" of its CSV: run,points,seconds,points_per_s,read_s,deform_s,move_s,write_s,...
if command -v vdb_ax >/dev/null && [[ -x $build/bench/make_vdb_cache ]]; then
  echo "scaling_study: the peer: bench/vdb_cache_bench.sh at $peer_points points"
  VDB_CACHE_CSV=$scratch/vdb_cache.csv bash "$repo/bench/vdb_cache_bench.sh" "$build" "$peer_points" \
    >"$scratch/vdb_cache.log" 2>&1 || { tail -5 "$scratch/vdb_cache.log" >&2; die "bench/vdb_cache_bench.sh failed"; }
  awk -F, -v machine="$machine" '
    $1 == "ax"         { print "peer,vdb_ax,uniform,linear,inverse," $2 ",8,2," $3 "," $4 ",,,,,,,,," machine }
    $1 == "linear-cpu" { print "peer,probedeform-cpu,uniform,linear,inverse," $2 ",8,2," $3 "," $4 ",,,,,,,,," machine }
    $1 == "lie-cpu" || $1 == "lie-vulkan" || $1 == "linear-vulkan" {
      print "vdb," $1 ",uniform," ($1 ~ /^lie/ ? "lie" : "linear") ",inverse," $2 ",8,2," $3 "," $4 ",,,,,,,,," machine }' \
    "$scratch/vdb_cache.csv" >>"$csv"
else
  echo "scaling_study: vdb_ax or $build/bench/make_vdb_cache missing: the AX peer left out" >&2
fi

"$plot" "$csv" "$png"
echo "scaling_study: wrote $csv and $png in $((SECONDS - start_seconds)) s"

# The Markdown tables of the plotted sweeps, for the README: points/s by backend, against
# the points and against the probes.
awk -F, '
  function rate(r) { return r >= 1e9 ? sprintf("%.2fG", r / 1e9) : r >= 1e6 ? sprintf("%.1fM", r / 1e6) : sprintf("%.0fk", r / 1e3) }
  function add(table, x, column) {
    if (!((table, column) in seen)) { seen[table, column] = 1; columns[table] = columns[table] "," column }
    if (!((table, x) in seen_x)) { seen_x[table, x] = 1; xs[table] = xs[table] "," x }
    value[table, x, column] = rate($10)
  }
  NR > 1 && ($1 == "points" || $1 == "limit") { add("points", $6, $2) }
  NR > 1 && $1 == "probes" { add("probes", $7, $2 " " $5) }
  END {
    split("points probes", tables, " ")
    for (t = 1; t <= 2; ++t) {
      table = tables[t]
      nc = split(substr(columns[table], 2), cs, ",")
      nx = split(substr(xs[table], 2), x, ",")
      line = "| " table; rule = "|---"
      for (c = 1; c <= nc; ++c) { line = line " | " cs[c]; rule = rule "|---" }
      print "\n" line " |"; print rule "|"
      for (i = 1; i <= nx; ++i) {
        line = "| " x[i]
        for (c = 1; c <= nc; ++c) line = line " | " ((table, x[i], cs[c]) in value ? value[table, x[i], cs[c]] : "-")
        print line " |"
      }
    }
  }' "$csv"
