#!/usr/bin/env bash
# The compose files as Docker Compose reads them (docker-compose config -q: the Compose file schema,
# unknown keys refused), alone and as they are combined; a copy with a misspelt key must fail.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
command -v docker-compose >/dev/null || { echo "compose_check: docker-compose not installed (deploy/install-deps.sh)" >&2; exit 1; }
for files in "compose.yaml" "compose.yaml compose.gpu.yaml" "compose.lb.yaml"; do
  args=()
  for f in $files; do args+=(-f "$f"); done
  docker-compose "${args[@]}" config -q
  echo "compose_check: $files ok"
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
sed 's/^    healthcheck:/    healthchek:/' compose.yaml >"$work/compose.yaml"
if docker-compose -f "$work/compose.yaml" config -q 2>/dev/null; then
  echo "compose_check: a misspelt key passed" >&2
  exit 1
fi
echo "compose_check: the misspelt control fails"
