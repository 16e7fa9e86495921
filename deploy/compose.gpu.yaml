# The replica on an NVIDIA GPU (EGL through glvnd; the image ships the 10_nvidia.json vendor file):
#   docker compose -f deploy/compose.yaml -f deploy/compose.gpu.yaml up -d --build
# Needs the NVIDIA Container Toolkit on the host. `graphics` in the capabilities makes the toolkit
# mount the driver's EGL library; without it EGL finds no GPU and the server falls back to
# llvmpipe (GET /readyz names the renderer).
services:
  sparseview:
    environment:
      NVIDIA_DRIVER_CAPABILITIES: graphics,utility,compute
      NVIDIA_VISIBLE_DEVICES: all
      SPARSEVIEW_GL: egl
    deploy:
      resources:
        reservations:
          devices:
            - driver: nvidia
              count: 1
              capabilities: [gpu]
