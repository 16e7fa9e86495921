#!/usr/bin/env bash
# Clean-build time of sparseview (issue 19): exports the committed tree (git archive HEAD) into a
# fresh directory, configures and builds everything as deploy/build.sh does (Ninja and clang-14
# when installed, unless the arguments or CC/CXX say otherwise: deploy/new_build_args.sh; all
# cores) with ccache off, and prints the compiler, the core count, the load average before and
# after, the wall time and the CPU time (user + sys over all processes). On a shared machine the
# wall time depends on the other load; the CPU time is the comparable figure (on N idle cores the
# wall time is about CPU / N).
#   bench/build_time.sh [--keep] [extra CMake configure arguments]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
keep=false
if [ "${1:-}" = "--keep" ]; then keep=true; shift; fi
work=$(mktemp -d "${TMPDIR:-/tmp}/sv-build-time.XXXXXX")
if ! $keep; then trap 'rm -rf "$work"' EXIT; fi
git -C "$root" archive --format=tar --prefix=src/ HEAD | tar -x -C "$work"
jobs=$(nproc 2>/dev/null || echo 2)
export CCACHE_DISABLE=1
echo "build_time: commit $(git -C "$root" rev-parse --short HEAD), $jobs cores," \
  "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
source "$root/deploy/new_build_args.sh"
new_args=()
sv_new_build_args new_args "$@"
start=$(date +%s.%N)
cmake -S "$work/src" -B "$work/build" "${new_args[@]}" -DSPARSEVIEW_CCACHE=OFF "$@" \
  >"$work/configure.log" 2>&1 || { cat "$work/configure.log" >&2; exit 1; }
echo "build_time: $(sv_build_compiler "$work/build")," \
  "$(grep -c '^build [^:]*\.o:' "$work/build/build.ninja" 2>/dev/null || echo '?') objects"
/usr/bin/time -f "%e %U %S" -o "$work/time.txt" cmake --build "$work/build" -j"$jobs" \
  >"$work/build.log" 2>&1 || { tail -50 "$work/build.log" >&2; exit 1; }
end=$(date +%s.%N)
read -r _ user sys <"$work/time.txt"
awk -v t0="$start" -v t1="$end" -v u="$user" -v s="$sys" -v n="$jobs" 'BEGIN {
  w = t1 - t0
  printf "build_time: wall %.0f s (%.1f min, configure included), CPU %.0f s (%.1f min: user %.0f + sys %.0f); CPU / %d cores = %.1f min\n",
    w, w / 60, u + s, (u + s) / 60, u, s, n, (u + s) / 60 / n }'
echo "build_time: load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
if $keep; then echo "build_time: kept $work"; fi
