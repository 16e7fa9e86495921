#!/usr/bin/env bash
# Builds and runs the renderer benchmark (bench/render_bench.cc) on an NVIDIA GPU through EGL's
# device platform, in one short run (a few minutes), plus the renderer's GL tests on that device
# as a correctness check (exactness vs cv::warpPerspective, pixel convention, composition).
#
#   bench/gpu_bench.sh            # results in $OUT (if set) or out/gpu-bench/
#
# Nothing is downloaded: the machine needs the build dependencies of deploy/install-deps.sh and
# the NVIDIA driver's EGL (libEGL_nvidia, registered with glvnd). If CMake cannot configure there,
# a prebuilt benchmark carried in build-render/bin/sv_render_bench is used when it can run.
set -uo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${SPARSEVIEW_GPU_BUILD:-$root/build-gpu}"
out="${OUT:-$root/out/gpu-bench}"
mkdir -p "$out"
log="$out/gpu_bench.log"
exec > >(tee -a "$log") 2>&1

echo "== machine"
date -u
uname -a
nproc
(nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv 2>&1 || echo "nvidia-smi absent") |
  tee "$out/nvidia-smi.txt"
ls /usr/share/glvnd/egl_vendor.d/ 2>/dev/null || echo "no glvnd EGL vendor files"

# The EGL device platform with the first hardware device (auto skips Mesa's software device).
export SPARSEVIEW_GL=egl
unset DISPLAY WAYLAND_DISPLAY
jobs=$(nproc)
[ "$jobs" -gt 16 ] && jobs=16

bench=""
echo "== build ($build)"
if command -v cmake >/dev/null && cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release \
    -DSPARSEVIEW_BUILD_TESTS=ON -DSPARSEVIEW_BUILD_BENCHMARKS=ON >"$out/cmake.log" 2>&1; then
  if cmake --build "$build" -j"$jobs" --target sv_render_bench >"$out/build.log" 2>&1; then
    bench="$build/bin/sv_render_bench"
  else
    echo "build failed: tail of $out/build.log"; tail -20 "$out/build.log"
  fi
  # Tests are optional (need GoogleTest); failures to build them do not stop the benchmark.
  cmake --build "$build" -j"$jobs" --target render_test >"$out/build-tests.log" 2>&1 ||
    echo "render tests not built (see build-tests.log)"
else
  echo "cmake configure failed or cmake absent: tail of $out/cmake.log"
  tail -20 "$out/cmake.log" 2>/dev/null
fi
if [ -z "$bench" ] && [ -x "$root/build-render/bin/sv_render_bench" ]; then
  if ldd "$root/build-render/bin/sv_render_bench" | grep -q "not found"; then
    echo "prebuilt benchmark lacks libraries here:"; ldd "$root/build-render/bin/sv_render_bench" | grep "not found"
  else
    bench="$root/build-render/bin/sv_render_bench"
    echo "using the prebuilt $bench"
  fi
fi

status=0
if [ -n "$bench" ]; then
  echo "== render benchmark (EGL device)"
  # Context strings (vendor/renderer) are in the JSON "context" and printed at the top.
  timeout 420 "$bench" --benchmark_min_time=0.2 \
    --benchmark_out="$out/render_bench_gpu.json" --benchmark_out_format=json \
    --benchmark_counters_tabular=true | tee "$out/render_bench_gpu.txt"
  status=${PIPESTATUS[0]}
else
  echo "no benchmark binary: nothing measured"
  status=3
fi

for t in render_test; do
  if [ -x "$build/tests/$t" ]; then
    echo "== $t (EGL)"
    timeout 120 "$build/tests/$t" --gtest_filter='*egl*:GlContextSelection.*:GlBackendParse.*' \
      --gtest_brief=1 2>&1 | tail -40 | tee "$out/$t.txt"
  fi
done
echo "== done (status $status); results in $out"
exit "$status"
