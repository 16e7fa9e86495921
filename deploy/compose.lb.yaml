# Three sparseview replicas sharing one scene store, behind nginx with scene-affine consistent
# hashing (deploy/nginx/sparseview.conf):
#   docker compose -f deploy/compose.lb.yaml up -d --build
#   curl -i http://localhost:8080/v1/scenes/demo    # X-Sparseview-Replica names who answered
# A PUT or DELETE on any replica is served by all of them within about a second (the store's
# generation file; server/http/scene_store.h). Checked offline by ctest (deploy_compose_config,
# deploy_nginx_config); the same nginx configuration runs for real in deploy_scale_out_test
# (Balancer.*).

x-replica: &replica
  build:
    context: ..
    dockerfile: Dockerfile
  image: sparseview:latest
  environment:
    SPARSEVIEW_TOKEN: ${SPARSEVIEW_TOKEN:-}
  volumes:
    - scenes:/var/lib/sparseview
  healthcheck:
    test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /readyz HTTP/1.0\\r\\n\\r\\n' >&3 && head -n 1 <&3 | grep -q ' 200 '"]
    interval: 10s
    timeout: 3s
    start_period: 60s
    retries: 3
  stop_grace_period: 40s
  restart: unless-stopped

services:
  sparseview-1:
    <<: *replica
    hostname: sparseview-1
  sparseview-2:
    <<: *replica
    hostname: sparseview-2
  sparseview-3:
    <<: *replica
    hostname: sparseview-3
  balancer:
    image: nginx:1.26
    ports:
      - "8080:8080"
    volumes:
      - ./nginx/sparseview.conf:/etc/nginx/conf.d/default.conf:ro
    depends_on:
      sparseview-1:
        condition: service_healthy
      sparseview-2:
        condition: service_healthy
      sparseview-3:
        condition: service_healthy
    restart: unless-stopped

volumes:
  scenes:
