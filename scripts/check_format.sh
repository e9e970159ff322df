#!/usr/bin/env bash
# Checks that every C++ source (src/, include/, tests/, bench/, python/; not the GLSL of
# shaders/) is as .clang-format writes it: lists the files that are not and exits 1. With
# --fix, rewrites them.
#
#   bash scripts/check_format.sh [--fix]
set -euo pipefail
cd "$(dirname "$0")/.."

formatter=$(command -v clang-format-14 || command -v clang-format || true)
[[ -n $formatter ]] || { echo "check_format: clang-format is not installed (apt-get install clang-format)" >&2; exit 2; }

mapfile -t files < <(git ls-files 'src/*.cpp' 'src/*.hpp' 'src/*.inc' 'include/*.hpp' 'tests/*.cpp' 'tests/*.hpp' 'bench/*.cpp' 'bench/*.hpp' 'python/*.cpp' 'python/*.hpp')
if [[ ${1:-} == --fix ]]; then
  "$formatter" -i --style=file "${files[@]}"
  exit 0
fi

unformatted=()
for file in "${files[@]}"; do
  "$formatter" --style=file "$file" | cmp -s - "$file" || unformatted+=("$file")
done
if ((${#unformatted[@]})); then
  echo "check_format: ${#unformatted[@]} of ${#files[@]} files differ from .clang-format (bash scripts/check_format.sh --fix):" >&2
  printf '  %s\n' "${unformatted[@]}" >&2
  exit 1
fi
echo "check_format: ${#files[@]} files as .clang-format writes them"
