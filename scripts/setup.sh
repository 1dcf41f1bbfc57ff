#!/usr/bin/env bash
# Installs every Debian package PSP needs. Idempotent and non-interactive.
# Package choices and pitfalls: docs/architecture.md, "Dependencies" (from the measured deps_eval).
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  # neural networks: libtorch needs OpenBLAS-OpenMP explicitly, else reference BLAS (20x slower)
  libtorch-dev libopenblas0-openmp
  # data-parallel training: the Gloo headers c10d's process group includes (issue 19)
  libgloo-dev
  # rigid-body dynamics (libqhull-dev fixes MuJoCo's CMake config)
  libmujoco-dev libqhull-dev
  # maths, CLI, JSON, formatting, logging
  libeigen3-dev libcli11-dev nlohmann-json3-dev libfmt-dev libspdlog-dev
  # npz files
  libzip-dev zlib1g-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  # rendering
  libcairo2-dev
  # test-only: numpy reads the .npz files back (Debian's /usr/bin/python3)
  python3-numpy
  # test-only oracle for the QP solver (GPL-2+, never linked: loaded by the test at run time)
  r-cran-quadprog
  # the browser viewer's test: headless Chromium (driven by playwright-core from npm)
  chromium
  # fuzzing and the sanitizer pass (scripts/fuzz.sh, scripts/sanitize.sh): clang with libFuzzer
  clang libclang-rt-14-dev
  # the format check (scripts/check_format.sh, CI)
  clang-format
)
# the viewer's build fetches three.js and uPlot with npm (an existing Node.js with npm is kept)
command -v npm > /dev/null || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed" >&2
  exit 0
fi

echo "setup: installing ${missing[*]}" >&2
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
