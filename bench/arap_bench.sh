#!/usr/bin/env bash
# The mesh deformer against mesh size: bench_arap (mesh::ArapSolver) beside bench_cgal_arap
# (CGAL::Surface_mesh_deformation), on assets/tentacle.ply subdivided to at least 10k, 25k,
# 50k, 100k and 200k vertices (bench/mesh_subdivision.hpp) and posed by
# assets/rigs/tentacle_swirl.json.
#
#   cmake --build BUILD --target bench_arap bench_cgal_arap     (this script builds nothing)
#   bash bench/arap_bench.sh BUILD [VERTEX_COUNTS]               (default 10000,25000,50000,100000,200000)
#
#   ARAP_THREADS=N   TBB threads for bench_arap (default 1: CGAL's solve and rotations are
#                    single-threaded, and CHOLMOD here uses the reference BLAS; 0: all cores)
#   CGAL_ALGORITHM   original (default) or sre
#
# bench_cgal_arap is optional (built only where CMake found CGAL): without it the CGAL
# columns are "-". Writes bench/results/arap.csv, one row per mesh: our columns, CGAL's,
# and the ratios frame1_s / cgal_iteration_s and factor_s / cgal_preprocess_s (below 1:
# ours is faster). A few minutes on 2 cores at the default sizes.
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
[[ $# -ge 1 ]] || { echo "usage: bash bench/arap_bench.sh BUILD_DIR [VERTEX_COUNTS]" >&2; exit 2; }
build=$(realpath -m "$1")
counts=${2:-10000,25000,50000,100000,200000}
threads=${ARAP_THREADS:-1}
algorithm=${CGAL_ALGORITHM:-original}
ours=$build/bench/bench_arap
cgal=$build/bench/bench_cgal_arap
csv=$repo/bench/results/arap.csv

die() { echo "arap_bench: error: $*" >&2; exit 2; }
[[ $counts =~ ^[1-9][0-9]*(,[1-9][0-9]*)*$ ]] || die "vertex counts: expected N,N,..., got '$counts'"
[[ -x $ours ]] || die "$ours: not built (cmake --build $build --target bench_arap)"

scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

cpu=$(sed -n 's/^model name[[:space:]]*: *//p' /proc/cpuinfo | head -1)
cores=$(grep -c '^processor' /proc/cpuinfo)
echo "arap_bench: machine: ${cpu:-unknown CPU}, $cores cores (/proc/cpuinfo)"
echo "arap_bench: solver backend: $("$ours" --print-backend), bench_arap threads: $threads"
echo

"$ours" --vertices "$counts" --threads "$threads" --csv "$scratch/ours.csv"
have_cgal=0
if [[ -x $cgal ]]; then
  have_cgal=1
  echo
  "$cgal" --vertices "$counts" --algorithm "$algorithm" --csv "$scratch/cgal.csv"
else
  echo "arap_bench: $cgal not built (CGAL not found): CGAL columns left out"
  echo "mesh,vertices,faces,cgal_preprocess_s,cgal_iteration_s,cgal_setup_s" >"$scratch/cgal.csv"
fi

# Joins the two CSVs by mesh name (ours decides the rows) and adds the ratios.
mkdir -p "$(dirname "$csv")"
awk -F, -v OFS=, '
  NR == FNR { if (FNR > 1) { pre[$1] = $4; it[$1] = $5; setup[$1] = $6 } next }
  FNR == 1 { print $0, "cgal_preprocess_s,cgal_iteration_s,cgal_setup_s,frame1_over_cgal_iteration,factor_over_cgal_preprocess"; next }
  {
    p = ($1 in pre) ? pre[$1] : "-"; i = ($1 in it) ? it[$1] : "-"; s = ($1 in setup) ? setup[$1] : "-"
    r1 = (i != "-" && i > 0) ? sprintf("%.4f", $6 / i) : "-"
    r2 = (p != "-" && p > 0) ? sprintf("%.4f", $4 / p) : "-"
    print $0, p, i, s, r1, r2
  }' "$scratch/cgal.csv" "$scratch/ours.csv" >"$csv"

echo
printf '%-14s %8s %8s %9s %9s %9s %9s %10s %10s %9s %9s\n' mesh vertices faces factor targets frame1 frame5 \
  cgal_pre cgal_iter f1/cgal fac/cgal
tail -n +2 "$csv" | while IFS=, read -r mesh v f factor targets frame1 frame5 _weights pre iter _setup r1 r2; do
  printf '%-14s %8s %8s %9s %9s %9s %9s %10s %10s %9s %9s\n' "$mesh" "$v" "$f" "$factor" "$targets" "$frame1" \
    "$frame5" "$pre" "$iter" "$r1" "$r2"
done
echo "seconds; factor: ArapSolver constructor; frame1/frame5: solve() with 1/5 iterations (median of frames);"
if ((have_cgal)); then
  echo "cgal_pre: preprocess(); cgal_iter: deform(1, 0) ($algorithm ARAP); f1/cgal, fac/cgal: ours over CGAL's"
fi
echo "arap_bench: wrote $csv"
