#!/usr/bin/env bash
# Memory of a replica against its scene budget (issue 18): starts `sparseview serve` with
# --max-scene-memory BUDGET, uploads SCENES copies of a house scene (VIEWS views of 768x576,
# `sparseview synth`), then renders view 0 of each in turn for ROUNDS rounds, so that every render
# after the first round reloads an evicted scene. Samples the process's resident memory (VmRSS,
# /proc) after every request and prints: RSS after start, peak and final RSS, what the store says
# is loaded, and the overhead = peak RSS - budget. A pod's memory limit must be the budget plus
# that overhead (README, "Deploy"; deploy/k8s/overlays/*).
#   bench/serve_memory.sh                        # 12 scenes of 10 views, budget 100 MB, 3 rounds
#   options: --scenes N --views N --budget MB --rounds N --workers N --bin PATH
#            --max-overhead MB   exit 1 when the peak RSS exceeds budget + this (manifests: 384)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin="$root/build/bin/sparseview"
scenes=12 views=10 budget=100 rounds=3 workers=2 max_overhead=""
while [ $# -gt 0 ]; do
  case "$1" in
    --scenes) scenes="$2"; shift 2 ;;
    --views) views="$2"; shift 2 ;;
    --budget) budget="$2"; shift 2 ;;
    --rounds) rounds="$2"; shift 2 ;;
    --workers) workers="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    --max-overhead) max_overhead="$2"; shift 2 ;;
    *) echo "serve_memory: unknown option $1" >&2; exit 2 ;;
  esac
done
work=$(mktemp -d)
pid=""
trap '[ -n "$pid" ] && kill "$pid" 2>/dev/null; [ -n "$pid" ] && wait "$pid" 2>/dev/null; rm -rf "$work"' EXIT

"$bin" synth --preset house --views "$views" --size 768x576 --out "$work/scene" >/dev/null
tar -C "$work/scene" -cf "$work/scene.tar" .

"$bin" serve --data "$work/data" --no-demo --port 0 --threads 2 --render-workers "$workers" \
  --max-scene-memory "$budget" >"$work/stdout" 2>"$work/log" &
pid=$!
for _ in $(seq 400); do grep -q "serving http" "$work/stdout" 2>/dev/null && break; sleep 0.05; done
url=$(grep -o 'http://[^ ]*/' "$work/stdout" | head -1)
[ -n "$url" ] || { cat "$work/log" >&2; echo "serve_memory: server did not start" >&2; exit 1; }
for _ in $(seq 400); do curl -sf "${url}readyz" >/dev/null && break; sleep 0.05; done

rss_mb() { awk '/^VmRSS:/ {printf "%.1f", $2 / 1024}' "/proc/$pid/status"; }
peak=0
sample() {
  local r
  r=$(rss_mb)
  peak=$(awk -v a="$peak" -v b="$r" 'BEGIN {print (b > a) ? b : a}')
}
start_rss=$(rss_mb)
errors=0
for i in $(seq 0 $((scenes - 1))); do
  code=$(curl -s -o /dev/null -w '%{http_code}' -X PUT -H 'Content-Type: application/x-tar' \
    --data-binary @"$work/scene.tar" "${url}v1/scenes/s$i")
  [ "$code" = 201 ] || { errors=$((errors + 1)); echo "serve_memory: PUT s$i answered $code" >&2; }
  sample
done
curl -sf "${url}v1/scenes/s0/views/0/seeds" >"$work/seeds.json"
t0=$(date +%s.%N)
for _ in $(seq "$rounds"); do
  for i in $(seq 0 $((scenes - 1))); do
    code=$(curl -s -o /dev/null -w '%{http_code}' -H 'Content-Type: application/json' \
      --data-binary @"$work/seeds.json" "${url}v1/scenes/s$i/render")
    [ "$code" = 200 ] || { errors=$((errors + 1)); echo "serve_memory: render s$i answered $code" >&2; }
    sample
  done
done
t1=$(date +%s.%N)
final=$(rss_mb)
metrics=$(curl -sf "${url}metrics")
loaded=$(echo "$metrics" | awk '/^sparseview_scene_memory_bytes / {printf "%.1f", $2 / 1048576}')
count=$(echo "$metrics" | awk '/^sparseview_scenes\{state="loaded"\}/ {print $2}')
evictions=$(echo "$metrics" | awk '/^sparseview_scene_evictions_total / {print $2}')
overhead=$(awk -v p="$peak" -v b="$budget" 'BEGIN {printf "%.1f", p - b}')
renders=$((scenes * rounds))
echo "| scenes | views | budget MB | RSS start MB | peak RSS MB | final RSS MB | loaded MB (scenes) | evictions | renders | s per render | errors | peak - budget MB |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
awk -v s="$scenes" -v v="$views" -v b="$budget" -v r0="$start_rss" -v p="$peak" -v f="$final" \
  -v l="$loaded" -v c="$count" -v e="$evictions" -v n="$renders" -v t0="$t0" -v t1="$t1" \
  -v err="$errors" -v o="$overhead" \
  'BEGIN {printf "| %d | %d | %d | %s | %s | %s | %s (%s) | %s | %d | %.2f | %d | %s |\n", s, v, b, r0, p, f, l, c, e, n, (t1 - t0) / n, err, o}'
[ "$errors" = 0 ] || exit 1
if [ -n "$max_overhead" ]; then
  if awk -v o="$overhead" -v m="$max_overhead" 'BEGIN {exit !(o > m)}'; then
    echo "serve_memory: peak RSS $peak MB exceeds the budget $budget MB + $max_overhead MB" >&2
    exit 1
  fi
  echo "serve_memory: peak RSS $peak MB is within the budget $budget MB + $max_overhead MB"
fi
