# Sourced by deploy/build.sh and bench/build_time.sh: the CMake arguments that a new build
# directory gets (a directory configured earlier keeps its generator and compiler).
#   sv_new_build_args NAME [the caller's configure arguments...]  -> array NAME
# - Ninja when installed, unless the arguments name a generator (-G): it starts a target's
#   compiles before the targets it links are linked, which keeps every core busy.
# - clang-14 when installed, unless CC/CXX or the arguments name a compiler: it compiles this
#   code base in about two thirds of g++ 12's time, and its code is as fast (bench/build_time.sh,
#   sv_pipeline_bench; README "Build time"). install-deps.sh installs it with the build packages.
sv_new_build_args() {
  local -n sv_args_out=$1
  shift
  sv_args_out=()
  local given=" $* "
  if command -v ninja >/dev/null && [[ "$given" != *" -G"* ]]; then sv_args_out+=(-G Ninja); fi
  if [ -z "${CC:-}${CXX:-}" ] && [[ "$given" != *"CMAKE_CXX_COMPILER"* ]] &&
    command -v clang-14 >/dev/null && command -v clang++-14 >/dev/null; then
    sv_args_out+=(-DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14)
  fi
}

# The C++ compiler a configured build directory uses (from its CMakeCache.txt).
#   sv_build_compiler BUILD_DIR
sv_build_compiler() {
  sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$1/CMakeCache.txt"
}
