#!/usr/bin/env bash
# The README's leave-one-out image-quality table: every view of each scene rendered from the
# others (or from its neighbours k-1 and k+1), seeded by half of the points it shares with them,
# scored against its own photograph over the whole hull of those points, nothing masked
# (`sparseview eval`). Scenes: the demo, a 5-view occlusion scene with 0.5 px noise, a planar
# scene, a pure rotation and Merton College I as imported (when the data is there).
# Usage: bash bench/loo_figures.sh [OUT_DIR]   (after deploy/build.sh; default build/loo)
# Prints one markdown row per scene; eval.json, renders and contact sheets stay in OUT_DIR.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
sv=build/bin/sparseview
out=${1:-build/loo}
data=${SPARSEVIEW_DATA:-$root/../shared/data}
mkdir -p "$out"

rows=()
run() {  # name, description, sources, scene-making command...
  local name=$1 what=$2 sources=$3
  shift 3
  rm -rf "${out:?}/$name" "${out:?}/$name.eval"
  "$@" --out "$out/$name" >/dev/null
  local line
  line=$($sv eval "$out/$name" --sources "$sources" --out "$out/$name.eval" 2>/dev/null |
         grep '^leave-one-out')
  echo "$name: $line" >&2
  # "leave-one-out (...): N views, mean PSNR A dB (min B), mean SSIM C, coverage mean D% (min E%),
  #  gross mean F% (max G%)"
  rows+=("$(echo "$line" | sed -E 's/^leave-one-out \(([^)]*)\): ([0-9]+) views, mean PSNR ([0-9.]+) dB \(min ([0-9.]+)\), mean SSIM ([0-9.]+), coverage mean ([0-9.]+)% \(min ([0-9.]+)%\), gross mean ([0-9.]+)% \(max ([0-9.]+)%\).*/| '"$what"' | \1 | \2 | \3 | \4 | \5 | \7% | \8% | \9% |/')")
}

run demo "demo (\`synth --preset house-occluded --tjunctions\`)" others \
  $sv synth --preset house-occluded --tjunctions
run occluded5 "\`synth --preset house-occluded --views 5 --noise 0.5\`" adjacent \
  $sv synth --preset house-occluded --views 5 --noise 0.5
run planar "\`synth --preset planar --views 4\`" adjacent $sv synth --preset planar --views 4
run rotation "\`synth --preset rotation --views 4\`" adjacent \
  $sv synth --preset rotation --views 4
if [ -d "$data/merton_college" ]; then
  run merton "Merton College I (as imported)" others $sv import vgg "$data/merton_college"
else
  echo "loo_figures: no merton_college under $data; Merton skipped" >&2
fi

echo "| scene | sources | views | mean PSNR dB | worst view dB | mean SSIM | worst coverage | gross mean | gross worst |"
echo "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
printf '%s\n' "${rows[@]}"
