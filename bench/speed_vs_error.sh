#!/usr/bin/env bash
# Speed against error (issue 17): every transfer method and render setting of sparseview and its
# peers (OpenCV piecewise-affine warp, one global homography, epipolar intersection, resection DLT,
# the true-camera oracle) on the same leave-one-out request of each scene, timed over repeated
# requests in one process (sv_speed_vs_error) and scored like `sparseview eval`; with the
# numerical-stability table of the transfer's hard cases (sv_transfer_stability). Writes
# speed_vs_error.json, speed_vs_error.md (the tables) and speed_vs_error.svg (the Pareto plot,
# matplotlib: bench/speed_vs_error.py).
#
# Scenes: `sparseview synth --preset house-occluded --views 4` at 0 / 0.5 / 1 / 2 px noise, and
# Merton College I (`sparseview import vgg`) when SPARSEVIEW_DATA (or the build's SPARSEVIEW_DATA,
# or ../shared/data) holds merton_college/; skipped with a message otherwise. --quick: one small
# synthetic scene, fewer settings and requests (the ctest).
#
# Usage: bash bench/speed_vs_error.sh [--out DIR] [--quick] [--runs N]
#   default DIR: build/report (of SPARSEVIEW_BUILD_DIR when set: an existing build to use).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${SPARSEVIEW_BUILD_DIR:-$root/build}
out=""
quick=0
runs=""
usage() { sed -n '15,16s/^# \{0,1\}//p' "${BASH_SOURCE[0]}"; }
while [ $# -gt 0 ]; do
  case $1 in
    --out) [ $# -ge 2 ] || { echo "speed_vs_error: --out needs a directory" >&2; exit 2; }
      out=$2; shift 2 ;;
    --out=*) out=${1#--out=}; shift ;;
    --quick) quick=1; shift ;;
    --runs) [ $# -ge 2 ] && [[ $2 =~ ^[1-9][0-9]*$ ]] ||
        { echo "speed_vs_error: --runs needs a positive integer" >&2; exit 2; }
      runs=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "speed_vs_error: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
out=${out:-$build/report}
[ -n "$runs" ] || runs=$([ $quick = 1 ] && echo 3 || echo 15)

bin=$build/bin
for exe in sparseview sv_speed_vs_error sv_transfer_stability; do
  if [ ! -x "$bin/$exe" ]; then
    echo "speed_vs_error: $bin/$exe is missing; build it first:" \
         "cmake --build $build --target sparseview sv_speed_vs_error sv_transfer_stability" >&2
    exit 2
  fi
done
# Debian's python3-matplotlib (deploy/install-deps.sh) lives with /usr/bin/python3; a python3
# earlier on PATH (a virtualenv, pyenv) may not have it.
python=""
for py in ${PYTHON:-} python3 /usr/bin/python3; do
  if command -v "$py" >/dev/null && "$py" -c 'import matplotlib' 2>/dev/null; then
    python=$py
    break
  fi
done
if [ -z "$python" ]; then
  echo "speed_vs_error: no python3 with matplotlib; install python3-matplotlib" \
       "(deploy/install-deps.sh) or name one with PYTHON=" >&2
  exit 2
fi
data=${SPARSEVIEW_DATA:-}
if [ -z "$data" ] && [ -f "$build/CMakeCache.txt" ]; then
  data=$(sed -n 's/^SPARSEVIEW_DATA:[A-Z]*=//p' "$build/CMakeCache.txt")
fi
data=${data:-$root/../shared/data}

mkdir -p "$out"
work=$(mktemp -d "$out/.work.XXXXXX")
trap 'rm -rf "$work"' EXIT
start=$SECONDS
load_start=$(cut -d' ' -f1 /proc/loadavg 2>/dev/null || echo "?")
log() { echo "speed_vs_error: $*" >&2; }

scene_args=()
skipped=()
if [ $quick = 1 ]; then
  log "quick: one 3-view 384x288 synthetic scene at 0.5 px noise, $runs requests per row"
  "$bin/sparseview" synth --preset house-occluded --views 3 --size 384x288 --focal 350 \
    --noise 0.5 --out "$work/synth_0.5" >/dev/null
  scene_args+=(--scene "synthetic 0.5 px=$work/synth_0.5")
  skipped+=("--quick: Merton College and the 0 / 1 / 2 px scenes left out")
else
  for noise in 0 0.5 1 2; do
    log "synthetic scene, noise $noise px"
    "$bin/sparseview" synth --preset house-occluded --views 4 --noise "$noise" \
      --out "$work/synth_$noise" >/dev/null
    scene_args+=(--scene "synthetic $noise px=$work/synth_$noise")
  done
  if [ -d "$data/merton_college" ]; then
    log "Merton College I from $data/merton_college"
    "$bin/sparseview" import vgg "$data/merton_college" --out "$work/merton" >/dev/null
    scene_args+=(--scene "Merton College I=$work/merton"
                 --truth "Merton College I=$data/merton_college")
  else
    msg="Merton College I: no merton_college under '$data' (set SPARSEVIEW_DATA to its parent)"
    log "$msg; skipped"
    skipped+=("$msg")
  fi
fi

quick_flag=()
[ $quick = 1 ] && quick_flag=(--quick)
"$bin/sv_speed_vs_error" "${scene_args[@]}" --runs "$runs" "${quick_flag[@]}" \
  --out "$work/rows.json"
log "numerical-stability cases"
"$bin/sv_transfer_stability" --out "$work/stability.json"
skipped_args=()
for s in "${skipped[@]}"; do skipped_args+=(--skipped "$s"); done
"$python" "$root/bench/speed_vs_error.py" --rows "$work/rows.json" \
  --stability "$work/stability.json" --out "$out" --elapsed $((SECONDS - start)) \
  --load "$load_start to $(cut -d' ' -f1 /proc/loadavg 2>/dev/null || echo "?")" \
  "${skipped_args[@]}"
log "done in $((SECONDS - start)) s"
