# syntax=docker/dockerfile:1
#
# mugl-server image: built with the project's own scripts on Debian 12, run
# from a slim Debian 12 stage that holds only the server, the client (for the
# health check and admin calls), mugl-train (the distributed training Job of
# deploy/k8s/training runs it with command: mugl-train) and the shared
# libraries they load.
#
#   scripts/fetch-weights        # optional: bakes the published weights in
#   docker build -f deploy/docker/Dockerfile -t mugl-serve:dev .
#   docker run --rm -p 50051:50051 -p 8080:8080 -p 9464:9464 mugl-serve:dev
#   # weights mounted at run time instead:
#   docker run --rm -v "$PWD/weights:/models:ro" -p 50051:50051 mugl-serve:dev
#   # a model repository instead of one checkpoint (arguments replace the
#   # whole CMD, so give the addresses too; docs/operations.md):
#   docker run --rm -v "$PWD/weights/repository:/repository:ro" -p 50051:50051 \
#     mugl-serve:dev --model_repository=/repository \
#     --model_repository_poll_interval_s=5 --default_model=mugl \
#     --address=0.0.0.0:50051 --http_address=0.0.0.0:8080 --metrics_host=0.0.0.0
#
# Build context: the repository root (see /.dockerignore). The published
# weights are baked in when the context has them: the imported
# weights/mugl-official-199.mugl, or the release files in weights/release/
# (model_199.pt, skeleton.npy, viewpoint.npy, classes.txt), which are checked
# against scripts/mugl-official.sha256 and imported with mugl-import here.
# Without either the image has an empty /models: mount a volume there.

ARG DEBIAN_IMAGE=debian:12
ARG RUNTIME_IMAGE=debian:12-slim

# ---------------------------------------------------------------------------
FROM ${DEBIAN_IMAGE} AS build
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
WORKDIR /src
# The package step first, so source edits do not re-run it.
COPY scripts/ scripts/
RUN bash scripts/setup && rm -rf /var/lib/apt/lists/*
COPY . .
# MUGL_BUILD_JOBS: compile jobs (default: all cores of the build machine).
ARG MUGL_BUILD_JOBS
RUN MUGL_BUILD_JOBS="${MUGL_BUILD_JOBS:-$(nproc)}" bash scripts/build
# Weights: import the release when it is in the context, else take an
# imported checkpoint; scripts/fetch-weights does both (and verifies).
RUN mkdir -p /out/bin /out/models \
 && cp build/server/mugl-server build/client/cli/mugl-client \
      build/tools/mugl-train /out/bin/ \
 && if [ -f weights/release/model_199.pt ] || [ -f weights/mugl-official-199.mugl ]; then \
      MUGL_OFFICIAL_DIR=weights/release bash scripts/fetch-weights \
      && cp weights/mugl-official-199.mugl /out/models/; \
    else \
      echo "no published weights in the build context: mount them at /models"; \
    fi \
 && bash deploy/docker/runtime-packages /out/bin/mugl-server /out/bin/mugl-client \
      /out/bin/mugl-train \
      > /out/runtime-packages.txt \
 && cat /out/runtime-packages.txt

# ---------------------------------------------------------------------------
FROM ${RUNTIME_IMAGE} AS runtime
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
# Only the packages that own the libraries the three programs load (found by
# deploy/docker/runtime-packages from their ELF NEEDED entries in the build
# stage), and LibTorch's BLAS pointed at OpenBLAS as scripts/setup does.
COPY --from=build /out/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update \
 && xargs -a /tmp/runtime-packages.txt \
      env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
 && update-alternatives --set libblas.so.3-x86_64-linux-gnu \
      /usr/lib/x86_64-linux-gnu/openblas-pthread/libblas.so.3 \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt \
 && groupadd --system --gid 10001 mugl \
 && useradd --system --uid 10001 --gid mugl --no-create-home \
      --home-dir /nonexistent --shell /usr/sbin/nologin mugl
COPY --from=build /out/bin/ /usr/local/bin/
COPY --from=build --chown=root:root /out/models/ /models/

USER 10001:10001
WORKDIR /tmp
# 50051: MotionGenerator, health, reflection. 8080: the HTTP/JSON API and
# the playground page (docs/http.md). 9464: Prometheus /metrics.
# The admin service (50052) listens on loopback by default: reach it with
# `docker exec CONTAINER mugl-client load-checkpoint ...`.
EXPOSE 50051 8080 9464
# The server drains on SIGTERM: health NOT_SERVING, new calls UNAVAILABLE,
# admitted calls finish within --drain_timeout_s (30 s), exit 0. Give
# `docker stop` more than that: docker stop -t 40 (compose: stop_grace_period).
STOPSIGNAL SIGTERM
# grpc.health.v1.Health/Check through the client: SERVING once the model is
# loaded; NOT_SERVING before that and while draining.
HEALTHCHECK --interval=10s --timeout=5s --start-period=60s --retries=3 \
  CMD ["/bin/sh", "-c", "mugl-client health --target 127.0.0.1:50051 --deadline 4 || exit 1"]
ENTRYPOINT ["/usr/local/bin/mugl-server"]
# One checkpoint, the simplest for `docker run`. Compose and Kubernetes
# (deploy/) replace this with --model_repository on a read-only volume.
CMD ["--checkpoint=/models/mugl-official-199.mugl", \
     "--checkpoint_dir=/models", \
     "--address=0.0.0.0:50051", \
     "--http_address=0.0.0.0:8080", \
     "--admin_address=127.0.0.1:50052", \
     "--metrics_host=0.0.0.0", "--metrics_port=9464", \
     "--drain_timeout_s=30", \
     "--max_connection_age_s=300"]
