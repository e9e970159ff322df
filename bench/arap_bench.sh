#!/usr/bin/env bash
# The mesh deformer beside CGAL's: bench_arap (mesh::ArapSolver) and bench_cgal_arap
# (CGAL::Surface_mesh_deformation) on the same meshes, posed alike (bench/mesh_subdivision.hpp).
#
#   cmake --build BUILD --target bench_arap bench_cgal_arap     (this script builds nothing)
#   bash bench/arap_bench.sh BUILD [INPUT ...]
#
# Each INPUT is one of
#   N,N,...        the bundled assets/tentacle.ply uniformly subdivided to at least these
#                  vertex counts, posed by assets/rigs/tentacle_swirl.json (the default:
#                  10000,25000,50000,100000,200000)
#   MESH           any mesh file (.ply with faces, .obj, .off), as it is, posed by a rig
#                  fitted to its bounding box (a fixed end and a turning end)
#   MESH:L,L,...   the same at these Loop subdivision levels (0: as it is)
#   cgal-meshes    Debian's libcgal-demo meshes, extracted into a scratch folder for the
#                  run: armadillo.off, and refined_elephant.off with its Loop subdivision
#                  (the same as .../armadillo.off .../refined_elephant.off:0,1)
#
#   ARAP_THREADS=N   TBB threads for bench_arap (default 1: CGAL's solve and rotations are
#                    single-threaded; 0: all cores)
#   CGAL_ALGORITHM   original (default) or sre
#
# bench_cgal_arap is optional (built only where CMake found CGAL): without it the CGAL
# columns are "-". Writes bench/results/arap.csv, one row per mesh: our columns, CGAL's,
# and the ratios frame1_s / cgal_iteration_s and factor_s / (cgal_setup_s +
# cgal_preprocess_s), CGAL's construction and preprocess together (below 1: ours is
# faster). A few minutes on 2 cores at the default sizes.
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
[[ $# -ge 1 ]] || { echo "usage: bash bench/arap_bench.sh BUILD_DIR [N,N,... | MESH | MESH:LEVELS | cgal-meshes] ..." >&2; exit 2; }
build=$(realpath -m "$1")
shift
(($# > 0)) || set -- 10000,25000,50000,100000,200000
threads=${ARAP_THREADS:-1}
algorithm=${CGAL_ALGORITHM:-original}
ours=$build/bench/bench_arap
cgal=$build/bench/bench_cgal_arap
csv=$repo/bench/results/arap.csv
cgal_data=/usr/share/doc/libcgal-dev/data.tar.gz

die() { echo "arap_bench: error: $*" >&2; exit 2; }
[[ -x $ours ]] || die "$ours: not built (cmake --build $build --target bench_arap)"

scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

# Each input becomes the options both programs take (one line per run).
runs=()
for input in "$@"; do
  if [[ $input =~ ^[1-9][0-9]*(,[1-9][0-9]*)*$ ]]; then
    runs+=("--vertices $input")
  elif [[ $input == cgal-meshes ]]; then
    [[ -f $cgal_data ]] || die "cgal-meshes: $cgal_data not found (apt-get install libcgal-demo)"
    tar -xzf "$cgal_data" -C "$scratch" data/meshes/armadillo.off data/meshes/refined_elephant.off ||
      die "cgal-meshes: $cgal_data has no data/meshes/armadillo.off or refined_elephant.off"
    runs+=("--mesh $scratch/data/meshes/armadillo.off --loop 0" "--mesh $scratch/data/meshes/refined_elephant.off --loop 0,1")
  else
    file=$input levels=0
    if [[ ! -e $file && $input =~ ^(.+):([0-9]+(,[0-9]+)*)$ ]]; then
      file=${BASH_REMATCH[1]} levels=${BASH_REMATCH[2]}
    fi
    [[ -f $file ]] || die "$input: not a file, a vertex count list N,N,... or cgal-meshes"
    [[ $file != *[[:space:]]* ]] || die "$file: a path with spaces is not supported"
    runs+=("--mesh $(realpath "$file") --loop $levels")
  fi
done

cpu=$(sed -n 's/^model name[[:space:]]*: *//p' /proc/cpuinfo | head -1)
cores=$(grep -c '^processor' /proc/cpuinfo)
echo "arap_bench: machine: ${cpu:-unknown CPU}, $cores cores (/proc/cpuinfo)"
echo "arap_bench: solver backend: $("$ours" --print-backend), bench_arap threads: $threads"
echo

# Runs one program on every input and concatenates the CSVs (one header).
run_all() {
  local program=$1 out=$2
  shift 2
  local k=0 run
  for run in "${runs[@]}"; do
    # shellcheck disable=SC2086  # the options are split on purpose (no spaces in paths)
    "$program" $run "$@" --csv "$scratch/part$k.csv"
    if ((k == 0)); then cat "$scratch/part$k.csv"; else tail -n +2 "$scratch/part$k.csv"; fi >>"$out"
    k=$((k + 1))
    echo
  done
}

run_all "$ours" "$scratch/ours.csv" --threads "$threads"
have_cgal=0
if [[ -x $cgal ]]; then
  have_cgal=1
  run_all "$cgal" "$scratch/cgal.csv" --algorithm "$algorithm"
else
  echo "arap_bench: $cgal not built (CGAL not found): CGAL columns left out"
  echo "mesh,vertices,faces,cgal_preprocess_s,cgal_iteration_s,cgal_setup_s" >"$scratch/cgal.csv"
fi

# Joins the two CSVs by mesh name (ours decides the rows) and adds the ratios.
mkdir -p "$(dirname "$csv")"
awk -F, -v OFS=, '
  NR == FNR { if (FNR > 1) { pre[$1] = $4; it[$1] = $5; setup[$1] = $6 } next }
  FNR == 1 { print $0, "cgal_preprocess_s,cgal_iteration_s,cgal_setup_s,frame1_over_cgal_iteration,factor_over_cgal_setup_preprocess"; next }
  {
    p = ($1 in pre) ? pre[$1] : "-"; i = ($1 in it) ? it[$1] : "-"; s = ($1 in setup) ? setup[$1] : "-"
    r1 = (i != "-" && i > 0) ? sprintf("%.4f", $6 / i) : "-"
    r2 = (p != "-" && p + s > 0) ? sprintf("%.4f", $4 / (p + s)) : "-"
    print $0, p, i, s, r1, r2
  }' "$scratch/cgal.csv" "$scratch/ours.csv" >"$csv"

echo
printf '%-22s %8s %8s %9s %9s %9s %10s %10s %10s %9s %9s\n' mesh vertices faces factor frame1 frame5 \
  cgal_setup cgal_pre cgal_iter f1/cgal fac/cgal
tail -n +2 "$csv" | while IFS=, read -r mesh v f factor _targets frame1 frame5 _weights pre iter setup r1 r2; do
  printf '%-22s %8s %8s %9s %9s %9s %10s %10s %10s %9s %9s\n' "$mesh" "$v" "$f" "$factor" "$frame1" "$frame5" \
    "$setup" "$pre" "$iter" "$r1" "$r2"
done
echo "seconds; factor: the ArapSolver constructor (repair, H, its factor); frame1/frame5: solve() with 1/5"
echo "iterations (median of frames)"
if ((have_cgal)); then
  echo "cgal_setup: constructor and region/control insertion; cgal_pre: preprocess(); cgal_iter: deform(1, 0)"
  echo "($algorithm ARAP); f1/cgal: frame1 / cgal_iter; fac/cgal: factor / (cgal_setup + cgal_pre)"
fi
echo "arap_bench: wrote $csv"
