#!/usr/bin/env bash
# Runs the shell commands of README.md and docs/*.md, so that every example stays true.
#
#   bash tests/docs/run_doc_commands.sh [BUILD_DIR]     (default: the repository's build/)
#
# The rule: a fenced block whose info string is exactly `sh` (a line ```sh) is run. Every
# other fence is not: ```text and ```json for output and illustrations (placeholders such
# as my_cache.vdb go there), and ```sh no-test for real commands too slow or too heavy for
# a test (the set-up scripts, the benchmarks).
#
# Each block runs in its own `bash -e -o pipefail`, from the repository root, in file order;
# a block may use what an earlier block of the same file wrote (under out/, ignored by
# git). The docs call the program build/src/probedeform: where BUILD_DIR is another
# folder, `build/src/` and `build/bench/` in the commands are read as BUILD_DIR's.
# Exit status 0 when every block succeeds; 1 otherwise, each failure named by file and
# line with the end of its output. About ten seconds.
set -uo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)" || { echo "run_doc_commands.sh: no build folder ${1:-$root/build}" >&2; exit 2; }
if [[ ! -x "$build/src/probedeform" ]]; then
  echo "run_doc_commands.sh: $build/src/probedeform not found: build it first (scripts/build.sh)" >&2
  exit 2
fi
cd "$root"
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT

# Writes each ```sh block of file $1 to $scratch/NNNN.sh, its first line's number in NNNN.line.
extract() {
  awk -v dir="$scratch" -v start="$2" '
    !inside && /^```/ {
      info = substr($0, 4); sub(/[ \t]+$/, "", info)
      inside = 1; run = (info == "sh")
      if (run) { n++; name = sprintf("%s/%04d", dir, start + n); print NR + 1 > (name ".line"); close(name ".line") }
      next
    }
    inside && /^```[ \t]*$/ { inside = 0; if (run) close(name ".sh"); next }
    inside && run { print > (name ".sh") }
    END { print n + 0 }
  ' "$1"
}

failures=0
blocks=0
files=(README.md docs/*.md)
for file in "${files[@]}"; do
  rm -f "$scratch"/*.sh "$scratch"/*.line
  count=$(extract "$file" 0)
  for ((i = 1; i <= count; ++i)); do
    base=$(printf '%s/%04d' "$scratch" "$i")
    line=$(cat "$base.line")
    script="$base.sh"
    if [[ "$build" != "$root/build" ]]; then
      sed -i -e "s#\(^\|[^[:alnum:]_./-]\)build/src/#\1$build/src/#g" \
             -e "s#\(^\|[^[:alnum:]_./-]\)build/bench/#\1$build/bench/#g" "$script"
    fi
    blocks=$((blocks + 1))
    if ! output=$(bash -e -o pipefail "$script" 2>&1); then
      failures=$((failures + 1))
      echo "FAILED: $file:$line"
      sed 's/^/    | /' "$script"
      echo "$output" | tail -n 15 | sed 's/^/    > /'
    fi
  done
done
echo "run_doc_commands.sh: $blocks blocks, $failures failed"
[[ $failures -eq 0 ]]
