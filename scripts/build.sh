#!/usr/bin/env bash
# Configures and builds probedeform (Release) into build/.
set -euo pipefail
cd "$(dirname "$0")/.."
# The Python module is built for Debian's interpreter, the one install_deps.sh gives NumPy
# and pybind11, even where another python3 (pyenv, a virtualenv) comes first on PATH; pass
# -DPython3_EXECUTABLE=... to build it for another.
python=()
[ -x /usr/bin/python3 ] && python=(-DPython3_EXECUTABLE=/usr/bin/python3)
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release "${python[@]}" "$@"
cmake --build build --parallel "$(nproc)"
