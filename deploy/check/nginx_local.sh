#!/usr/bin/env bash
# Writes PREFIX/nginx.conf: deploy/nginx/sparseview.conf (the balancer's site configuration, as
# deploy/compose.lb.yaml mounts it) inside a minimal main configuration that runs unprivileged on
# this machine, with the replicas' addresses (sparseview-1..3:8080, names only Docker's DNS
# resolves) replaced by the given loopback ports and the listen port by LISTEN. Nothing else of
# the site configuration changes. Used by nginx_check.sh (nginx -t) and tests/deploy (nginx in
# front of three real replicas).
# Usage: nginx_local.sh PREFIX LISTEN PORT1 PORT2 PORT3 [SITE_CONF]
set -euo pipefail
if [ $# -lt 5 ]; then
  echo "usage: nginx_local.sh PREFIX LISTEN PORT1 PORT2 PORT3 [SITE_CONF]" >&2
  exit 2
fi
prefix=$1 listen=$2
site=${6:-$(dirname "${BASH_SOURCE[0]}")/../nginx/sparseview.conf}
mkdir -p "$prefix/logs" "$prefix/temp"
sed -e "s/server sparseview-1:8080/server 127.0.0.1:$3/" \
    -e "s/server sparseview-2:8080/server 127.0.0.1:$4/" \
    -e "s/server sparseview-3:8080/server 127.0.0.1:$5/" \
    -e "s/^\([[:space:]]*\)listen 8080;/\1listen 127.0.0.1:$listen;/" "$site" >"$prefix/site.conf"
for n in 1 2 3; do
  if grep -q "sparseview-$n:8080" "$prefix/site.conf"; then
    echo "nginx_local: could not place replica $n's address" >&2
    exit 1
  fi
done
user_line=""
if [ "$(id -u)" -eq 0 ]; then user_line="user $(id -un);"; fi
cat >"$prefix/nginx.conf" <<CONF
$user_line
worker_processes 1;
pid $prefix/nginx.pid;
error_log $prefix/logs/error.log warn;
events { worker_connections 256; }
http {
    access_log $prefix/logs/access.log;
    client_body_temp_path $prefix/temp/body;
    proxy_temp_path $prefix/temp/proxy;
    fastcgi_temp_path $prefix/temp/fastcgi;
    uwsgi_temp_path $prefix/temp/uwsgi;
    scgi_temp_path $prefix/temp/scgi;
    include $prefix/site.conf;
}
CONF
