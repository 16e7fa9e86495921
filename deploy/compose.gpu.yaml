# The replica on an NVIDIA GPU (EGL through glvnd; the image ships the 10_nvidia.json vendor file):
#   docker compose -f deploy/compose.yaml -f deploy/compose.gpu.yaml up -d --build
# Needs the NVIDIA Container Toolkit on the host. `graphics` in the capabilities makes the toolkit
# mount the driver's EGL library; without it EGL finds no GPU and the server falls back to
# llvmpipe (GET /readyz names the renderer). Which GPU is the device reservation's (count: 1), not
# NVIDIA_VISIBLE_DEVICES: "all" there would hand the container every GPU of the host.
services:
  sparseview:
    environment:
      NVIDIA_DRIVER_CAPABILITIES: graphics,utility,compute
      SPARSEVIEW_GL: egl
    deploy:
      resources:
        reservations:
          devices:
            - driver: nvidia
              count: 1
              capabilities: [gpu]
