# sparseview render service. Two stages; both reuse the scripts that CI runs.
#   docker build -t sparseview .
#   docker run -p 8080:8080 -v sparseview-data:/var/lib/sparseview sparseview   # the service
#   docker run --gpus all -p 8080:8080 sparseview                      # NVIDIA EGL through glvnd
# Health probes: GET /healthz (liveness), GET /readyz (GL context works, scenes loaded).
# Compose and Kubernetes files: deploy/compose*.yaml, deploy/k8s (README, "Deploy"). The runtime
# stage installs `install-deps.sh --runtime` only: the binary links no OpenCV imgcodecs, so
# GDAL, PROJ, HDF5 and poppler stay out (deploy/runtime-closure.sh states the closure's size).
FROM debian:bookworm AS build
WORKDIR /src
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN bash deploy/install-deps.sh --build && rm -rf /var/lib/apt/lists/*
COPY . .
RUN bash deploy/build.sh -DSPARSEVIEW_BUILD_TESTS=OFF -DSPARSEVIEW_BUILD_BENCHMARKS=OFF

FROM debian:bookworm-slim AS runtime
COPY deploy/install-deps.sh /opt/sparseview/install-deps.sh
RUN bash /opt/sparseview/install-deps.sh --runtime && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/bin/sparseview /usr/local/bin/sparseview
# glvnd finds EGL drivers only through vendor files (loaded in name order: NVIDIA before Mesa's
# 50_mesa.json). The NVIDIA container toolkit mounts libEGL_nvidia.so.0 when asked for graphics
# but not always this file; without it EGL sees no GPU. Where the library is absent (CPU nodes)
# glvnd skips it and Mesa answers.
COPY deploy/egl/10_nvidia.json /usr/share/glvnd/egl_vendor.d/10_nvidia.json
ENV NVIDIA_DRIVER_CAPABILITIES=graphics,utility,compute \
    SPARSEVIEW_GL=auto
# A fixed uid/gid (the Kubernetes manifests' runAsUser and fsGroup).
RUN groupadd --system --gid 10001 sparseview && \
    useradd --system --uid 10001 --gid 10001 --create-home --home-dir /var/lib/sparseview sparseview
USER sparseview
VOLUME /var/lib/sparseview
EXPOSE 8080
ENTRYPOINT ["/usr/local/bin/sparseview"]
# Set SPARSEVIEW_TOKEN to require a bearer token for PUT and DELETE when the port is exposed.
STOPSIGNAL SIGTERM
# No curl in the image: bash's /dev/tcp asks /readyz (503 while loading or draining).
HEALTHCHECK --interval=10s --timeout=3s --start-period=60s --retries=3 \
  CMD ["bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/8080 && printf 'GET /readyz HTTP/1.0\\r\\n\\r\\n' >&3 && head -n 1 <&3 | grep -q ' 200 '"]
CMD ["serve", "--data", "/var/lib/sparseview", "--host", "0.0.0.0", "--port", "8080"]
