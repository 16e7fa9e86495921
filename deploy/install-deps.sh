#!/usr/bin/env bash
# Installs every Debian 12 package that sparseview's build, tests and server need.
# Idempotent: on a machine that already has them it checks and prints one line.
# Used by the README's two commands, by .ci/run (through them) and by the Dockerfile.
#   deploy/install-deps.sh            everything to build, test and run (default)
#   deploy/install-deps.sh --build    to build and run, without the browser the viewer test uses
#   deploy/install-deps.sh --runtime  only the shared libraries the sparseview binary needs
set -euo pipefail

runtime_packages=(
  ca-certificates
  libopencv-core406 libopencv-imgproc406 libopencv-imgcodecs406 libopencv-calib3d406
  libgmp10 libmpfr6
  libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri libosmesa6 libglvnd0
  libpng16-16 libturbojpeg0
)

packages=(
  build-essential cmake pkg-config git ca-certificates
  libopencv-dev libcgal-dev libgmp-dev libmpfr-dev libeigen3-dev
  libegl-dev libegl-mesa0 libgl-dev libgles-dev libgl1-mesa-dri libosmesa6-dev libglvnd-dev
  libboost-dev libboost-system-dev
  nlohmann-json3-dev libcli11-dev
  libpng-dev libturbojpeg0-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang-format curl wrk ccache
)
# Only the tests need these (tests/server/viewer_browser_test: the viewer in headless Chromium).
test_packages=(chromium)
# Movies (core/movie): H.264 in MP4 through FFmpeg's libraries (libavcodec has libx264).
packages+=(libavcodec-dev libavformat-dev libavutil-dev libswscale-dev)
runtime_packages+=(libavcodec59 libavformat59 libavutil57 libswscale6)

# The tests' npm packages (package.json, package-lock.json: the OpenAPI validator and
# playwright-core, which drives Debian's chromium and downloads no browser), with Node.js from
# Debian when no node is installed. Default mode only (the test command).
install_npm_packages() {
  [ -n "${1:-}" ] && return 0
  local root
  root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
  if ! command -v npm >/dev/null 2>&1; then
    echo "install-deps: installing nodejs npm"
    local sudo=""
    if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null
  fi
  if (cd "$root" && npm ls --silent >/dev/null 2>&1); then
    echo "install-deps: npm packages present"
  else
    echo "install-deps: npm ci (package-lock.json)"
    (cd "$root" && npm ci --no-audit --no-fund --silent)
  fi
}

if [ "${1:-}" = "--runtime" ]; then
  packages=("${runtime_packages[@]}")
elif [ "${1:-}" = "--build" ]; then
  :
elif [ -n "${1:-}" ]; then
  echo "install-deps: unknown option '$1' (accepted: --build, --runtime)" >&2
  exit 2
else
  packages+=("${test_packages[@]}")
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  install_npm_packages "${1:-}"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
install_npm_packages "${1:-}"
echo "install-deps: done"
