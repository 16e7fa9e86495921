# One sparseview replica on one machine, scenes in a named volume:
#   docker compose -f deploy/compose.yaml -p sparseview up -d --build
#   curl http://localhost:8080/readyz
# With an NVIDIA GPU: add -f deploy/compose.gpu.yaml. Three replicas behind nginx:
# deploy/compose.lb.yaml. Checked offline by ctest (deploy_compose_config, deploy_yamllint).

services:
  sparseview:
    build:
      context: ..
      dockerfile: Dockerfile
    image: sparseview:latest
    ports:
      - "8080:8080"
    environment:
      # Required for PUT and DELETE when set (the port is reachable beyond this machine).
      SPARSEVIEW_TOKEN: ${SPARSEVIEW_TOKEN:-}
    volumes:
      - scenes:/var/lib/sparseview
    healthcheck:
      # The image has no curl: bash's /dev/tcp asks GET /readyz (200 once the scenes are loaded
      # and the GL context works, 503 while draining).
      test: ["CMD", "bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /readyz HTTP/1.0\\r\\n\\r\\n' >&3 && head -n 1 <&3 | grep -q ' 200 '"]
      interval: 10s
      timeout: 3s
      start_period: 60s
      retries: 3
    # SIGTERM drains (in-flight renders finish, --drain-timeout 30 s); compose waits this long.
    stop_grace_period: 40s
    restart: unless-stopped

volumes:
  scenes:
