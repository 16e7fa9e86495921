#!/usr/bin/env bash
# Load benchmark of the HTTP render service (issue 6): starts `sparseview serve` on a free port with
# a fresh data directory, uploads a scene, and runs wrk against POST /v1/scenes/NAME/render at 1, 4
# and 16 concurrent clients: distinct PNG and JPEG still frames, distinct JPEG interactive frames,
# a repeated JPEG request (the render cache) and the same with its ETag (304); prints a markdown
# table of p50/p99 latency, throughput and errors, plus the Server-Timing stages of one request.
#
#   bench/serve_load.sh                                  # the demo scene (needs core/synth)
#   bench/serve_load.sh --scene DIR --seeds FILE         # e.g. Merton imported with
#                                                        #   sparseview import vgg ... --out DIR
#   options: --duration 10s  --clients "1 4 16"  --sources 0,2  --bin build/bin/sparseview
#            --workers N (render workers, default: cores)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin="$root/build/bin/sparseview"
scene="" seeds="" duration="10s" clients="1 4 16" sources="" workers=""
while [ $# -gt 0 ]; do
  case "$1" in
    --scene) scene="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --clients) clients="$2"; shift 2 ;;
    --sources) sources="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    --workers) workers="$2"; shift 2 ;;
    *) echo "serve_load: unknown option $1" >&2; exit 2 ;;
  esac
done
command -v wrk >/dev/null || { echo "serve_load: wrk is not installed (deploy/install-deps.sh)" >&2; exit 2; }
work=$(mktemp -d)
trap 'kill $pid 2>/dev/null || true; wait $pid 2>/dev/null || true; rm -rf "$work"' EXIT

if [ -z "$scene" ]; then
  "$bin" synth --out "$work/demo" >/dev/null
  scene="$work/demo"
  seeds=$(ls "$scene"/novel/*.seeds.json | head -1)
fi
[ -f "$scene/scene.json" ] || { echo "serve_load: $scene has no scene.json" >&2; exit 2; }
[ -f "$seeds" ] || { echo "serve_load: give --seeds FILE (a seeds document)" >&2; exit 2; }

args=(serve --data "$work/data" --no-demo --port 0 --render-queue 1024)
[ -n "$workers" ] && args+=(--render-workers "$workers")
"$bin" "${args[@]}" >"$work/stdout" 2>"$work/log" &
pid=$!
for _ in $(seq 200); do grep -q "serving http" "$work/stdout" 2>/dev/null && break; sleep 0.05; done
url=$(grep -o 'http://[^ ]*/' "$work/stdout" | head -1)
[ -n "$url" ] || { cat "$work/log" >&2; echo "serve_load: server did not start" >&2; exit 1; }
tar -C "$scene" -cf - . | curl -sf -X PUT -H 'Content-Type: application/x-tar' --data-binary @- \
  "${url}v1/scenes/bench" >/dev/null

for variant in png jpeg jpeg_interactive; do
  python3 - "$seeds" "$variant" "$sources" >"$work/$variant.json" <<'PY'
import json, sys
doc = json.load(open(sys.argv[1]))
doc["format"] = "png" if sys.argv[2] == "png" else "jpeg"
if sys.argv[2] == "jpeg_interactive":
    doc["interactive"] = True
if sys.argv[3]:
    doc["sources"] = [int(s) for s in sys.argv[3].split(",")]
print(json.dumps(doc))
PY
done
status=$(curl -s -o "$work/probe" -w '%{http_code}' -D "$work/probe.h" -H 'Content-Type: application/json' \
  --data-binary @"$work/jpeg.json" "${url}v1/scenes/bench/render")
if [ "$status" != 200 ]; then
  echo "serve_load: a single render answered $status: $(cat "$work/probe")" >&2
  exit 1
fi
size=$(python3 -c "import json; d=json.load(open('$seeds')); print(f\"{d['width']}x{d['height']}\")")
echo "scene $(basename "$scene"), output $size, $(nproc) cores, $duration per cell"
echo "Server-Timing (one JPEG request): $(grep -i '^server-timing' "$work/probe.h" | cut -d' ' -f2- | tr -d '\r')"
echo
etag=$(grep -i '^etag:' "$work/probe.h" | cut -d' ' -f2- | tr -d '\r')
echo "| request | clients | p50 ms | p99 ms | req/s | errors |"
echo "| --- | ---: | ---: | ---: | ---: | ---: |"
# Rows: distinct PNG and JPEG still frames and JPEG interactive frames (every request differs, so
# neither the render cache nor an ETag answers it); the same JPEG request repeated (the render
# cache answers); the same with its ETag in If-None-Match (304).
for row in "png still:png:1:" "jpeg still:jpeg:1:" "jpeg interactive:jpeg_interactive:1:" \
           "jpeg repeated (cache):jpeg:0:" "jpeg If-None-Match (304):jpeg:0:$etag"; do
  IFS=: read -r name variant distinct inm <<<"$row"
  for c in $clients; do
    line=$(SV_BODY="$work/$variant.json" SV_PATH="/v1/scenes/bench/render" SV_DISTINCT="$distinct" \
      SV_INM="$inm" wrk -t "$(( c < $(nproc) ? c : $(nproc) ))" -c "$c" -d "$duration" --latency \
      -s "$root/bench/serve_load.lua" "$url" | grep '^RESULT')
    read -r _ n errors p50 p99 rps <<<"$line"
    echo "| $name | $c | $p50 | $p99 | $rps | $errors |"
  done
done
