#!/usr/bin/env bash
# The editor's live preview end to end: `probedeform edit` on a seeded cloud of POINTS points
# (every one of them in the preview below 2,000,000), and REQUESTS POSTs of the tentacle's rig
# to api/preview (and to api/weights) in turn with curl, each as the page sends it.
#
#   bash bench/editor_preview_bench.sh [build-dir] [points] [requests]   (defaults: build, 1000000, 10)
#
# Needs `cmake --build BUILD --target probedeform` with the editor. The cloud (x y z in the
# tentacle's box, awk's generator with a fixed seed) is written once per point count into
# BUILD/bench/editor_preview/. The server runs on a free port (its URL read from its stderr)
# and is stopped by its PID at the end. One request first (not timed: what the session
# builds once), then REQUESTS timed, in turn on one kept-alive connection (one curl, as the
# page's fetches share one); prints each request's seconds (curl's time_total), the median,
# the server's CPU seconds a request, and updates per second over the whole run (REQUESTS /
# wall seconds).
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$(realpath -m "${1:-$repo/build}")
points=${2:-1000000}
requests=${3:-10}
probedeform=$build/src/probedeform
rig=$repo/assets/rigs/tentacle_swirl.json
scratch=$build/bench/editor_preview

die() { echo "editor_preview_bench: error: $*" >&2; exit 2; }
[[ $points =~ ^[1-9][0-9]*$ ]] || die "points: expected a positive integer, got '$points'"
[[ $requests =~ ^[1-9][0-9]*$ ]] || die "requests: expected a positive integer, got '$requests'"
[[ -x $probedeform ]] || die "$probedeform: not built (cmake --build $build --target probedeform)"
command -v curl >/dev/null || die "curl: missing"

mkdir -p "$scratch"
cloud=$scratch/cloud_$points.xyz
if [[ ! -f $cloud ]]; then
  echo "editor_preview_bench: generating $points points into $cloud"
  awk -v n="$points" 'BEGIN { srand(20140801); for (i = 0; i < n; ++i)
    printf "%.6f %.6f %.6f\n", 2 * rand() - 1, 2 * rand() - 1, 3.5 * rand() }' >"$cloud.tmp"
  mv "$cloud.tmp" "$cloud"
fi

log=$scratch/server.log
"$probedeform" edit "$rig" "$cloud" --port 0 2>"$log" &
server=$!
trap 'kill "$server" 2>/dev/null || true; wait "$server" 2>/dev/null || true' EXIT
url=
for _ in $(seq 600); do  # reading the cloud takes a while
  url=$(sed -n 's/^probedeform: edit: open //p' "$log")
  [[ -n $url ]] && break
  kill -0 "$server" 2>/dev/null || { cat "$log" >&2; die "the server stopped"; }
  sleep 0.1
done
[[ -n $url ]] || die "no URL on the server's stderr after 60 s"

# `post API BYTES COUNT`: COUNT POSTs in turn by one curl over one kept-alive connection, as
# the page sends them; prints each one's seconds, and fails unless each answer is 200 with
# BYTES bytes.
post() {
  local api=$1 bytes=$2 count=$3 args=() code size seconds
  for _ in $(seq "$count"); do args+=(-o /dev/null "$url$api"); done
  curl -s -w '%{http_code} %{size_download} %{time_total}\n' -H 'Content-Type: text/plain' \
    --data-binary @"$rig" "${args[@]}" | while read -r code size seconds; do
    [[ $code == 200 && $size == "$bytes" ]] || die "$api: HTTP $code, $size bytes (expected $bytes)"
    echo "$seconds"
  done
}

# The server's CPU time so far (user + system, all its threads), in clock ticks.
server_ticks() { awk '{ print $14 + $15 }' "/proc/$server/stat"; }

# `measure API BYTES`: one untimed request, then REQUESTS timed ones. The server's CPU
# seconds a request tell the work apart from the waits of a machine shared with other jobs.
measure() {
  local api=$1 bytes=$2 start end ticks times
  post "$api" "$bytes" 1 >/dev/null
  ticks=$(server_ticks)
  start=$(date +%s.%N)
  times=$(post "$api" "$bytes" "$requests")
  end=$(date +%s.%N)
  ticks=$(($(server_ticks) - ticks))
  [[ $(wc -l <<<"$times") == "$requests" ]] || die "$api: fewer answers than requests"
  echo "editor_preview_bench: $api: seconds: $(tr "\n" " " <<<"$times")"
  sort -g <<<"$times" | awk -v n="$requests" -v wall="$(echo "$end - $start" | bc -l)" -v api="$api" \
    -v cpu="$(echo "$ticks / $(getconf CLK_TCK) / $requests" | bc -l)" \
    '{ t[NR] = $1 } END { m = (n % 2) ? t[(n + 1) / 2] : (t[n / 2] + t[n / 2 + 1]) / 2;
       printf "editor_preview_bench: %s: median %.4f s, server CPU %.4f s a request, %.2f updates/s (%d in %.3f s)\n",
              api, m, cpu, n / wall, n, wall }'
}

echo "editor_preview_bench: machine: $(nproc) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1)"
echo "editor_preview_bench: $points points, $rig, $requests requests each"
measure "api/preview?frame=12" $((points * 12))
measure "api/weights?frame=12&probe=1" $((points * 4))
