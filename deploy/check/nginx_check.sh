#!/usr/bin/env bash
# nginx -t on the balancer configuration (deploy/nginx/sparseview.conf) with this machine's
# nginx (Debian's; the compose file runs the nginx image of the same major syntax). A copy with a
# misspelt directive must fail, so that the check is known to parse for real.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
nginx=$(command -v nginx || echo /usr/sbin/nginx)
[ -x "$nginx" ] || { echo "nginx_check: nginx not installed (deploy/install-deps.sh)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
bash "$here/nginx_local.sh" "$work/ok" 18080 18081 18082 18083
"$nginx" -t -q -p "$work/ok" -c "$work/ok/nginx.conf" -e stderr
grep -q 'hash \$scene consistent;' "$work/ok/site.conf" || { echo "nginx_check: no 'hash \$scene consistent'" >&2; exit 1; }
sed 's/proxy_read_timeout/proxy_reed_timeout/' "$here/../nginx/sparseview.conf" >"$work/broken.conf"
bash "$here/nginx_local.sh" "$work/bad" 18080 18081 18082 18083 "$work/broken.conf"
if "$nginx" -t -q -p "$work/bad" -c "$work/bad/nginx.conf" -e stderr 2>"$work/bad.log"; then
  echo "nginx_check: a misspelt directive passed nginx -t" >&2
  exit 1
fi
echo "nginx_check: deploy/nginx/sparseview.conf ok (nginx -t; the misspelt control fails: $(head -c 120 "$work/bad.log"))"
