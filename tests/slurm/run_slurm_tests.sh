#!/usr/bin/env bash
# The farm on a real Slurm: a one-node cluster on this machine (slurm_cluster.sh), and on it
#  1. 24 frames in 4 array tasks, one task cancelled mid-run: its manifest records the frame it
#     was working on as cancelled (exit 143, SIGTERM), the check job names that frame, and what
#     is on disk is whole (no partial or temporary file);
#  2. the same job submitted again: it ends complete, byte for byte the frames of one local
#     `deform --frames`, and only the frames that were missing were computed again (the
#     manifests keep the others' timestamps);
#  3. a bad input frame: its task exits 2, the others 0, and the check job names the frame.
#
#   bash tests/slurm/run_slurm_tests.sh [BUILD_DIR]      (as root; ctest test slurm_farm)
#
# Exit status 0 passed, 1 failed, 77 skipped (not root, no packages, a daemon that did not
# start: said on stderr). About a minute. It runs in a folder whose name has a blank, so that
# the job scripts' quoting (--chdir, --output, the command lines) meets the real sbatch.
set -uo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
exe="$build/src/probedeform"
[[ -x "$exe" ]] || { echo "run_slurm_tests.sh: $exe not found: build it first" >&2; exit 1; }

source "$root/tests/slurm/slurm_cluster.sh"
slurm_cluster_start || { echo "run_slurm_tests.sh: SKIPPED: no Slurm cluster could be started" >&2; exit 77; }
work="$(mktemp -d '/tmp/probedeform farm test.XXXXXX')"
trap 'slurm_cluster_stop; rm -rf "$work"' EXIT
cd "$work"

failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
pass() { echo "ok: $*"; }

# Waits until none of the jobs $@ is queued or running (at most 150 s).
wait_jobs() {
  local ids deadline=$((SECONDS + 150))
  ids="$(IFS=,; echo "$*")"
  while [[ -n "$(squeue -h -j "$ids" 2>/dev/null)" ]]; do
    ((SECONDS < deadline)) || { fail "jobs $ids still queued after 150 s"; return 1; }
    sleep 0.3
  done
}
# "STATE EXIT" of job (or array element) $1, e.g. "COMPLETED 0:0".
job_state() {
  scontrol show job "$1" 2>/dev/null |
    awk '{for (i = 1; i <= NF; i++) { if ($i ~ /^JobState=/) s = substr($i, 10); if ($i ~ /^ExitCode=/) e = substr($i, 10) }}
         END { print s, e }'
}
# "FRAME FINISHED" of every frame record of the manifests $@ (a task manifest's layout).
frame_stamps() {
  awk '/^ "frames"/ { f = 1 } /^ "failures"/ { f = 0 } f && /^   "finished"/ { s = $2 } f && /^   "frame"/ { print $2, s }' "$@" |
    tr -d ',"' | sort -n
}
# Array $1's elements $2... ended with exit 0.
expect_completed() {
  local array="$1" t
  shift
  for t in "$@"; do
    [[ "$(job_state "${array}_$t")" == "COMPLETED 0:0" ]] || fail "job $array, task $t: $(job_state "${array}_$t")"
  done
}
# Check job $1 (its log $2) failed with exit 2 and a line matching $3; $4 says what was checked.
expect_check_names() {
  if [[ "$(job_state "$1")" == "FAILED 2:0" ]] && grep -Eq "$3" "$2"; then
    pass "$4: check job exits 2: $(grep -Eo "$3.{0,60}" "$2" | head -1)"
  else
    fail "$4: check job $(job_state "$1"): $(cat "$2" 2>/dev/null)"
  fi
}
same_outputs() {  # $1: folder of the farm's outputs; every frame of 1-24 equal to the local run's
  local f name differ=0
  for f in $(seq 1 24); do
    name="$(printf 'p.%04d.ply' "$f")"
    cmp -s "local/$name" "$1/$name" || { differ=$((differ + 1)); echo "  $1/$name differs or is missing" >&2; }
  done
  return "$differ"
}

# 24 frames: particles.ply (100k points), and for frames 13-18 (the third task's chunk) the
# same points ten times over (1M points, a few tenths of a second a frame) so that the task
# can be cancelled while it runs.
mkdir -p in local farm bad/in
small="$root/assets/particles.ply"
header_bytes=$(($(grep -abo -m1 'end_header' "$small" | cut -d: -f1) + 11))
grep -aq '^element vertex 100000$' <(head -c "$header_bytes" "$small") || { fail "particles.ply: unexpected header"; exit 1; }
{
  head -c "$header_bytes" "$small" | sed 's/^element vertex 100000$/element vertex 1000000/'
  for _ in $(seq 10); do tail -c +"$((header_bytes + 1))" "$small"; done
} >big.ply
cp "$small" small.ply
for f in $(seq 1 24); do
  if ((f >= 13 && f <= 18)); then ln big.ply "$(printf 'in/p.%04d.ply' "$f")"; else ln small.ply "$(printf 'in/p.%04d.ply' "$f")"; fi
done
rig="$root/assets/rigs/particles_six.json"
"$exe" deform "$rig" 'in/p.####.ply' -o 'local/p.####.ply' --frames 1-24 --quiet || { fail "local deform"; exit 1; }

farm_submit() { "$exe" farm slurm "$rig" 'in/p.####.ply' -o 'farm/p.####.ply' --frames 1-24 --tasks 4 --submit; }

# 1. Submitted, and the third task cancelled once it has recorded a frame.
read -r array check < <(farm_submit) || { fail "farm slurm --submit"; exit 1; }
manifest2=farm/farm/manifests/task-2.json
deadline=$((SECONDS + 90))
until [[ -s "$manifest2" ]] && [[ "$(frame_stamps "$manifest2" | wc -l)" -ge 1 ]]; do
  ((SECONDS < deadline)) || { fail "task 2 recorded no frame in 90 s"; break; }
  sleep 0.1
done
scancel "${array}_2"
wait_jobs "$array" "$check"
recorded_before=$(frame_stamps "$manifest2" | wc -l)
if [[ "$(job_state "${array}_2")" == CANCELLED* ]] && ((recorded_before < 6)); then
  pass "task 2 cancelled after $recorded_before of its 6 frames"
else
  fail "task 2: $(job_state "${array}_2") with $recorded_before of 6 frames recorded (it was to be cancelled mid-run)"
fi
expect_completed "$array" 0 1 3
expect_check_names "$check" "farm/farm/logs/check-$check.out" 'frame 1[3-8]: cancelled on .*\(exit 143\): cancelled by SIGTERM' "after the cancel"
cancelled="$(grep -c '"status": 143' "$manifest2")"
((cancelled >= 1)) && pass "task 2's manifest records $cancelled frame(s) as cancelled" ||
  fail "task 2's manifest records no cancelled frame: $(cat "$manifest2")"
leftovers="$(find farm -name '.*probedeform-*')"
[[ -z "$leftovers" ]] && pass "no temporary file left" || fail "temporary files left: $leftovers"
partial=0
for out in farm/p.*.ply; do cmp -s "$out" "local/${out#farm/}" || partial=$((partial + 1)); done
((partial == 0)) && pass "every output on disk after the cancel is whole" || fail "$partial outputs differ after the cancel"
before="$(frame_stamps farm/farm/manifests/task-*.json)"

# 2. The same job again: every task skips what is complete.
sleep 1
resubmitted="$(date -u +%Y-%m-%dT%H:%M:%S.%3NZ)"
read -r array check < <(farm_submit) || { fail "farm slurm --submit, again"; exit 1; }
wait_jobs "$array" "$check"
expect_completed "$array" 0 1 2 3
[[ "$(job_state "$check")" == "COMPLETED 0:0" ]] && pass "check job: complete" ||
  fail "check job, again: $(job_state "$check"): $(cat "farm/farm/logs/check-$check.out")"
same_outputs farm && pass "24 frames in 4 tasks: byte for byte the local run's" || fail "outputs differ from the local run"
after="$(frame_stamps farm/farm/manifests/task-*.json)"
kept=0 recomputed=0
while read -r frame stamp; do
  old="$(awk -v f="$frame" '$1 == f { print $2 }' <<<"$before")"
  if [[ -n "$old" ]]; then
    [[ "$stamp" == "$old" ]] && kept=$((kept + 1)) || fail "frame $frame was complete, and was computed again"
  else
    [[ "$stamp" > "$resubmitted" ]] && recomputed=$((recomputed + 1)) || fail "frame $frame: finished $stamp, before the resubmission"
  fi
done <<<"$after"
if ((kept == $(wc -l <<<"$before") && kept + recomputed == 24 && recomputed == 6 - recorded_before)); then
  pass "resubmitted: $recomputed frames computed, $kept left alone"
else
  fail "resubmitted: $recomputed computed and $kept kept of 24 (expected $((6 - recorded_before)) and $((18 + recorded_before)))"
fi
grep -q 'already complete' farm/farm/logs/task-"${array}"_0.out && pass "a task says it skipped" ||
  fail "task 0's log does not say it skipped: $(cat farm/farm/logs/task-"${array}"_0.out)"

# 3. A bad frame: frame 7 of 8 is a PLY header without its points.
for f in $(seq 1 8); do ln small.ply "$(printf 'bad/in/q.%04d.ply' "$f")"; done
rm bad/in/q.0007.ply
head -c "$header_bytes" "$small" >bad/in/q.0007.ply
read -r array check < <("$exe" farm slurm "$rig" 'bad/in/q.####.ply' -o 'bad/q.####.ply' --frames 1-8 --tasks 4 --submit) ||
  { fail "farm slurm --submit of the bad sequence"; exit 1; }
wait_jobs "$array" "$check"
[[ "$(job_state "${array}_3")" == "FAILED 2:0" ]] && pass "the task of the bad frame exits 2" ||
  fail "task of the bad frame: $(job_state "${array}_3")"
expect_completed "$array" 0 1 2
expect_check_names "$check" "bad/farm/logs/check-$check.out" 'frame 7: failed on .*\(exit 2\): .*q\.0007\.ply' "the bad frame"

((failures == 0)) && echo "run_slurm_tests.sh: passed" || echo "run_slurm_tests.sh: $failures failed" >&2
((failures == 0))
