# sparseview render service. Two stages; both reuse the scripts that CI runs.
#   docker build -t sparseview .
#   docker run -p 8080:8080 -v sparseview-data:/var/lib/sparseview sparseview   # the service
#   docker run --gpus all -p 8080:8080 sparseview                      # NVIDIA EGL through glvnd
# Health probes: GET /healthz (liveness), GET /readyz (GL context works, scenes loaded).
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
# The NVIDIA container toolkit mounts its EGL vendor library for glvnd when asked for graphics.
ENV NVIDIA_DRIVER_CAPABILITIES=graphics,utility,compute \
    SPARSEVIEW_GL=auto
RUN useradd --system --create-home --home-dir /var/lib/sparseview sparseview
USER sparseview
VOLUME /var/lib/sparseview
EXPOSE 8080
ENTRYPOINT ["/usr/local/bin/sparseview"]
# Set SPARSEVIEW_TOKEN to require a bearer token for PUT and DELETE when the port is exposed.
STOPSIGNAL SIGTERM
CMD ["serve", "--data", "/var/lib/sparseview", "--host", "0.0.0.0", "--port", "8080"]
