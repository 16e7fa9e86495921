#!/usr/bin/env bash
# Scene load against views and points (issue 16). For each cell a synthetic scene
# (`sparseview synth --preset house-occluded --views V --surface-points P`; its tar holds
# scene.json and the images only, as a user's upload does) is uploaded to a fresh
# `sparseview serve` and the server is then restarted on the same data directory:
#   PUT store   the upload's Server-Timing "store" span: from the received body to the scene
#               extracted, validated, loaded and published (what the client waits for once its
#               bytes are sent); PUT total: the whole request through curl on localhost;
#   restart     the log's "scene loaded" ms (read, parse, decode, precompute) and the time from
#               the process start to that line (GL start-up and render-worker warm-up included);
#   1st render  Server-Timing total of the first render request after the restart (two sources,
#               768x576 JPEG, the between_0_1 seeds cut to views 0 and 1): it pays the pair
#               geometry, meshes and textures of the views it uses, once;
#   next render a second, distinct request (one seed moved by 1e-6 px) on the same views.
# Prints a markdown table.
#
#   bench/scene_load.sh [--views "6 20 50"] [--points "0 5000 16000"] [--bin build/bin/sparseview]
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
bin="$root/build/bin/sparseview"
views_list="6 20 50" points_list="0 5000 16000"
while [ $# -gt 0 ]; do
  case "$1" in
    --views) views_list="$2"; shift 2 ;;
    --points) points_list="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    *) echo "scene_load: unknown option $1 (accepted: --views, --points, --bin)" >&2; exit 2 ;;
  esac
done
[ -x "$bin" ] || { echo "scene_load: $bin is not built (deploy/build.sh)" >&2; exit 2; }
work=$(mktemp -d)
pid=""
trap '[ -n "$pid" ] && kill $pid 2>/dev/null; wait 2>/dev/null; rm -rf "$work"' EXIT

now_ms() { echo $(( $(date +%s%N) / 1000000 )); }
# Starts the server on $work/data; sets pid, url and start (ms).
start_server() {
  start=$(now_ms)
  "$bin" serve --data "$work/data" --no-demo --port 0 >"$work/stdout" 2>"$work/log" &
  pid=$!
  for _ in $(seq 600); do grep -q '"scenes loaded"' "$work/log" 2>/dev/null && break; sleep 0.02; done
  url=$(grep -o 'http://[^ ]*/' "$work/stdout" | head -1)
  [ -n "$url" ] || { cat "$work/log" >&2; echo "scene_load: server did not start" >&2; exit 1; }
}
stop_server() { kill -TERM "$pid"; wait "$pid" 2>/dev/null || true; pid=""; }
timing() { grep -i '^server-timing' "$1" | grep -o "$2;dur=[0-9.]*" | cut -d= -f2; }

echo "sparseview scene load, $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo
echo "| views | points | observations | PUT store ms | PUT total ms | restart: scene ms | restart: process start to loaded ms | 1st render ms | next render ms |"
echo "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
for views in $views_list; do
  for points in $points_list; do
    rm -rf "$work/scene" "$work/data"
    "$bin" synth --preset house-occluded --views "$views" --surface-points "$points" \
      --out "$work/scene" >/dev/null
    tar -C "$work/scene" -cf "$work/scene.tar" scene.json images
    read -r distinct observations < <(python3 - "$work/scene/scene.json" <<'PY'
import json, sys
views = json.load(open(sys.argv[1]))["views"]
print(len({p["id"] for v in views for p in v["points"]}), sum(len(v["points"]) for v in views))
PY
)
    python3 - "$work/scene/novel/000.seeds.json" "$work" <<'PY'
import json, sys
doc = json.load(open(sys.argv[1]))
doc["sources"] = [0, 1]
doc["format"] = "jpeg"
json.dump(doc, open(sys.argv[2] + "/first.json", "w"))
doc["seeds"][0]["x"] += 1e-6
json.dump(doc, open(sys.argv[2] + "/next.json", "w"))
PY
    start_server
    put_total=$(curl -sf --max-time 600 -o /dev/null -D "$work/put.h" -w '%{time_total}' -X PUT \
      -H 'Content-Type: application/x-tar' --data-binary @"$work/scene.tar" "${url}v1/scenes/s")
    put_store=$(timing "$work/put.h" store)
    stop_server
    start_server
    loaded_at=$(now_ms)
    scene_ms=$(grep '"scene loaded"' "$work/log" | grep -o '"ms":[0-9.]*' | cut -d: -f2)
    [ -n "$scene_ms" ] || { cat "$work/log" >&2; echo "scene_load: the scene did not load" >&2; exit 1; }
    for r in first next; do
      curl -sf --max-time 600 -o /dev/null -D "$work/$r.h" -H 'Content-Type: application/json' \
        --data-binary @"$work/$r.json" "${url}v1/scenes/s/render"
    done
    stop_server
    [ -n "${SCENE_LOAD_VERBOSE:-}" ] && grep -ih '^server-timing' "$work/first.h" "$work/next.h" >&2
    printf '| %s | %s | %s | %.0f | %.0f | %.0f | %d | %.0f | %.0f |\n' "$views" "$distinct" \
      "$observations" "$put_store" "$(python3 -c "print($put_total * 1000)")" "$scene_ms" \
      $((loaded_at - start)) "$(timing "$work/first.h" total)" "$(timing "$work/next.h" total)"
  done
done
