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
  libopencv-core406 libopencv-imgproc406 libopencv-calib3d406
  libopencv-features2d406 libopencv-flann406  # SIFT for import photos / seeds --photo (issue 15)
  libgmp10 libmpfr6
  libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri libosmesa6 libglvnd0
  libpng16-16 libturbojpeg0
  libssl3  # SHA-256 of the render answers' ETags (server/http/render_cache.cc)
)

packages=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libopencv-dev libcgal-dev libgmp-dev libmpfr-dev libeigen3-dev
  libegl-dev libegl-mesa0 libgl-dev libgles-dev libgl1-mesa-dri libosmesa6-dev libglvnd-dev
  libboost-dev libboost-system-dev
  nlohmann-json3-dev libcli11-dev
  libpng-dev libturbojpeg0-dev libssl-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang-format curl wrk ccache
  clang-14 lld-14  # The compiler and linker of a new build directory (deploy/new_build_args.sh).
)
# Only the tests need these (tests/server/viewer_browser_test: the viewer in headless Chromium).
test_packages=(chromium)
# Movies (core/movie): H.264 in MP4 through FFmpeg's libraries (libavcodec has libx264).
packages+=(libavcodec-dev libavformat-dev libavutil-dev libswscale-dev)
runtime_packages+=(libavcodec59 libavformat59 libavutil57 libswscale6)
# The offline deployment checks and the load-balancer test (tests/deploy): yamllint, nginx (-t,
# and in front of three replicas), docker-compose v1 (config -q), promtool (in prometheus).
test_packages+=(yamllint nginx-light docker-compose prometheus)
# The speed-against-error report's plot (bench/speed_vs_error.sh, issue 17; its ctest).
test_packages+=(python3-matplotlib)
# The sanitize and fuzz presets (CMakePresets.json, fuzz/): clang's sanitizer and libFuzzer
# runtimes.
test_packages+=(libclang-rt-14-dev)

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

# The Kubernetes schema check (deploy/check/k8s_check.mjs) runs on Node.js with the npm packages of
# deploy/check/package-lock.json; Debian's nodejs and npm when the machine has no Node.js.
with_npm=false
if [ -z "${1:-}" ]; then
  with_npm=true
  if ! command -v npm >/dev/null; then packages+=(nodejs npm); fi
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  echo "install-deps: done"
fi

if $with_npm; then
  # kubectl is no Debian 12 package that can render deploy/k8s: its kubernetes-client 1.20 embeds
  # kustomize v2, which refuses the overlays' `labels` (kustomize >= 4.1). This machine kind ships
  # a current kubectl; elsewhere the deploy_kustomize_* and deploy_k8s_schema* tests need one.
  if ! kubectl version --client 2>/dev/null | grep -Eq "Kustomize Version: v([4-9]|[1-9][0-9])"; then
    echo "install-deps: warning: no kubectl with kustomize v4+ on PATH (deploy_kustomize_* and" \
      "deploy_k8s_schema* tests need it; Debian 12's kubernetes-client 1.20 is too old)" >&2
  fi

  # npm ci only when a lock file changed since the last install (a stamp in node_modules/):
  # the repository root's (the OpenAPI validator and playwright-core, which drives Debian's
  # chromium and downloads no browser) and deploy/check's (kubernetes-models, typescript, yaml).
  # The root's also holds axe-core, the accessibility check the viewer's browser test runs.
  root_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
  for dir in "$root_dir" "$root_dir/deploy/check"; do
    lock_sum=$(sha256sum "$dir/package-lock.json" | cut -d' ' -f1)
    if [ "$(cat "$dir/node_modules/.sparseview-lock" 2>/dev/null)" != "$lock_sum" ]; then
      echo "install-deps: npm ci in .${dir#"$root_dir"}/"
      (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
      echo "$lock_sum" >"$dir/node_modules/.sparseview-lock"
    else
      echo "install-deps: npm packages present in .${dir#"$root_dir"}/"
    fi
  done
fi
