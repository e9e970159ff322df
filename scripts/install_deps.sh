#!/usr/bin/env bash
# Installs the Debian 12 packages probedeform builds and tests with, only those missing.
# Runs as root (or with sudo available).
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  # the code_format test's formatter
  clang-format
  libeigen3-dev nlohmann-json3-dev libcli11-dev libtbb-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libvulkan-dev mesa-vulkan-drivers glslang-tools spirv-tools vulkan-validationlayers
  libopenvdb-dev libboost-iostreams-dev libopenvdb-tools
  libsuitesparse-dev libtinyobjloader-dev
  # CHOLMOD's supernodal factor runs on BLAS: OpenBLAS instead of the reference one
  # (Debian's alternatives switch libblas.so.3), about 2x faster on the mesh solve. The
  # serial build: the supernodes of a mesh are too small for BLAS threads to pay, and
  # idle OpenBLAS threads spin on sched_yield beside TBB's.
  libopenblas0-serial
  libpng-dev libstb-dev
  # The manifests' checksum (XXH3, header-only); Slurm and MUNGE for the farm test, which
  # runs a one-node cluster on this machine (tests/slurm/run_slurm_tests.sh).
  libxxhash-dev slurm-wlm munge
  # The Python module (python/, docs/python.md) and its tests.
  python3-dev python3-numpy pybind11-dev python3-pytest
  # The browser probe editor (edit): its HTTP server, and the browser its test drives.
  libcpp-httplib-dev chromium
)
# The editor's page takes three.js from npm (web/package-lock.json): node and npm where the
# machine has none of its own.
command -v npm > /dev/null || packages+=(nodejs npm)

# three.js and puppeteer-core into web/node_modules; without npm's registry the build leaves
# the editor out (PROBEDEFORM_WITH_EDITOR=OFF) and its tests say so.
web="$(cd "$(dirname "$0")/../web" && pwd)"
web_packages() {
  if [ ! -d "$web/node_modules/three" ] && command -v npm > /dev/null; then
    (cd "$web" && timeout 300 npm ci --no-audit --no-fund --loglevel=error) ||
      echo "install_deps.sh: npm ci in web/ failed: the editor will be left out" >&2
  fi
}
trap web_packages EXIT

missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "installing: ${missing[*]}"
$sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq
$sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
