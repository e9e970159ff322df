#!/usr/bin/env bash
# The farm on a one-node Slurm cluster of this machine (tests/slurm/slurm_cluster.sh), as root:
#  - the overhead of a task: an array element of an empty chunk (`deform --chunk I/64` of a
#    one-frame range), submitted alone REPEATS times: submit -> start -> finish, from the
#    times the task's script writes; then 8 such elements in one array (2 CPUs);
#  - a 48-frame job of 1M points (make_vdb_cache's cloud, .vdb), run locally with one
#    `deform --frames 1-48` (and again with --manifest), then with `farm slurm --tasks N`
#    for N = 1, 2, 4: the wall time from the submission to the end of the array, and to
#    the end of the check job.
#
#   bash bench/farm_bench.sh [BUILD_DIR]       (REPEATS=5 POINTS=1000000 FRAMES=48 by default)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
exe="$build/src/probedeform"
make_cache="$build/bench/make_vdb_cache"
repeats="${REPEATS:-5}" points="${POINTS:-1000000}" frames="${FRAMES:-48}"
for program in "$exe" "$make_cache"; do
  [[ -x "$program" ]] || { echo "farm_bench.sh: $program not found: build it first" >&2; exit 2; }
done

source "$root/tests/slurm/slurm_cluster.sh"
slurm_cluster_start || exit 77
work="$(mktemp -d /tmp/probedeform-farm-bench.XXXXXX)"
trap 'slurm_cluster_stop; rm -rf "$work"' EXIT
cd "$work"

now() { date +%s.%N; }
wait_jobs() {  # until none of the jobs $@ is queued or running
  local ids
  ids="$(IFS=,; echo "$*")"
  while [[ -n "$(squeue -h -j "$ids" 2>/dev/null)" ]]; do sleep 0.05; done
}
seconds() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", b - a }'; }

# Other work on the machine shows in every wall time here: say how busy it was.
echo "== load average at the start: $(cut -d' ' -f1-3 /proc/loadavg)"
"$make_cache" --points "$points" --out cloud >/dev/null
mkdir -p in
for f in $(seq 1 "$frames"); do ln cloud/cache.vdb "$(printf 'in/c.%04d.vdb' "$f")"; done

# The overhead of one task: an empty chunk.
cat >empty.sbatch <<EOF
#!/bin/bash
#SBATCH --output=$work/empty-%A_%a.out
echo "start \$(date +%s.%N)"
'$exe' deform cloud/rig.json 'in/c.####.vdb' -o 'out/c.####.vdb' --frames 1-1 --chunk "\$SLURM_ARRAY_TASK_ID/64" --quiet
echo "end \$(date +%s.%N) status \$?"
EOF
mkdir -p out
echo "== one task of an empty chunk, submitted alone ($repeats times): seconds"
echo "submit->start start->end submit->end(squeue empty)"
for _ in $(seq 1 "$repeats"); do
  t0="$(now)"
  id="$(sbatch --parsable --array=0 empty.sbatch)"
  wait_jobs "$id"
  t1="$(now)"
  start="$(awk '/^start/ { print $2 }' "empty-${id}_0.out")"
  end="$(awk '/^end/ { print $2 }' "empty-${id}_0.out")"
  echo "$(seconds "$t0" "$start") $(seconds "$start" "$end") $(seconds "$t0" "$t1")"
done
t0="$(now)"
id="$(sbatch --parsable --array=0-7 empty.sbatch)"
wait_jobs "$id"
t1="$(now)"
last_start="$(cat "empty-${id}"_*.out | awk '/^start/ { if ($2 > m) m = $2 } END { print m }')"
echo "== 8 empty tasks in one array: $(seconds "$t0" "$t1") s from submit to the last one's end (last start after $(seconds "$t0" "$last_start") s)"

echo "== $frames frames of $points points (.vdb)"
t0="$(now)"
"$exe" deform cloud/rig.json 'in/c.####.vdb' -o 'out/c.####.vdb' --frames "1-$frames" --quiet
t1="$(now)"
echo "local, one deform --frames: $(seconds "$t0" "$t1") s"
rm -rf out
mkdir -p out
t0="$(now)"
"$exe" deform cloud/rig.json 'in/c.####.vdb' -o 'out/c.####.vdb' --frames "1-$frames" --quiet --manifest out/m.json
t1="$(now)"
echo "local, with --manifest (each frame's input and output hashed): $(seconds "$t0" "$t1") s"
rm -rf out
for tasks in 1 2 4; do
  cpus=$((tasks == 1 ? 2 : 1))
  mkdir -p "farm$tasks"
  t0="$(now)"
  read -r array check < <("$exe" farm slurm cloud/rig.json 'in/c.####.vdb' -o "farm$tasks/c.####.vdb" \
    --frames "1-$frames" --tasks "$tasks" --cpus "$cpus" --submit 2>/dev/null)
  wait_jobs "$array"
  t1="$(now)"
  wait_jobs "$check"
  t2="$(now)"
  state="$(scontrol show job "$check" | grep -o 'ExitCode=[0-9:]*')"
  echo "slurm, $tasks tasks of $cpus CPUs: array $(seconds "$t0" "$t1") s, with the check job $(seconds "$t0" "$t2") s (check $state)"
  rm -rf "farm$tasks"
done
echo "== load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
