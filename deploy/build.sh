#!/usr/bin/env bash
# Installs what is missing, configures and builds sparseview into build/ (build/bin/sparseview).
# Warnings are errors when CI=true. Extra arguments go to the CMake configure step.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
bash deploy/install-deps.sh --build  # The test command adds the test-only packages first.
# CI=true turns warnings into errors; otherwise the build keeps whatever it was configured with
# (a fresh build: warnings shown), so running the test command and the run command one after the
# other never flips the setting and recompiles everything.
werror_arg=()
if [ "${CI:-}" = "true" ]; then werror_arg=(-DSPARSEVIEW_WERROR=ON); fi
# A new build directory: Ninja and clang-14 when installed (deploy/new_build_args.sh); one
# configured earlier keeps its generator and compiler.
source deploy/new_build_args.sh
new_args=()
if [ ! -f build/CMakeCache.txt ]; then sv_new_build_args new_args "$@"; fi
mkdir -p build
if ! cmake -S . -B build "${new_args[@]}" "${werror_arg[@]}" "$@" >build/configure.log 2>&1; then
  cat build/configure.log >&2
  echo "build: configure FAILED" >&2
  exit 1
fi
jobs=$(nproc 2>/dev/null || echo 2)
werror=$(sed -n 's/^SPARSEVIEW_WERROR:BOOL=//p' build/CMakeCache.txt)
compiler=$(sv_build_compiler build)
echo "build: compiling with $jobs jobs and $(basename "$compiler") into build/ ($( [ "$werror" = ON ] && echo 'warnings are errors' || echo 'warnings shown'))"
cmake --build build -j"$jobs"
echo "build: ok (build/bin/sparseview)"
