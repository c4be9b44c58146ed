# mugl-serve on one Docker host: N mugl-server replicas behind nginx (gRPC
# and HTTP/JSON, balanced per call), Prometheus scraping every replica, Grafana with the
# mugl dashboard. The replicas serve a model repository (docs/operations.md,
# "Rolling out and rolling back a checkpoint"), a host folder mounted read-only
# at /repository: MUGL_REPOSITORY, default weights/repository/. From the
# repository root, the first time (the published weights as version 1 of the
# model "mugl"; the folder must exist, compose does not create it):
#
#   scripts/fetch-weights                    # writes weights/mugl-official-199.mugl
#   mkdir -p weights/repository/mugl/1
#   cp weights/mugl-official-199.mugl weights/repository/mugl/1/
#
# Then:
#
#   docker compose -f deploy/compose/compose.yaml up -d --build
#   build/client/cli/mugl-client --target 127.0.0.1:50051 generate \
#       --class "hand waving" --count 4 --seed 7 --out out/
#   curl -sS -X POST http://127.0.0.1:8080/v1/motions:generate \
#       -H 'Content-Type: application/json' \
#       -d '{"class_name": "hand waving", "count": 2, "seed": 7}'
#   docker compose -f deploy/compose/compose.yaml up -d --scale mugl=5
#
# A new checkpoint, on the host: every replica loads it within one poll
# interval (5 s) of the rename, and unpinned requests get it unless the
# labels file (weights/repository/mugl/labels, "stable 1") says otherwise:
#
#   mkdir weights/repository/mugl/.staging-2
#   cp new.mugl weights/repository/mugl/.staging-2/
#   mv weights/repository/mugl/.staging-2 weights/repository/mugl/2
#   curl -sS http://127.0.0.1:8080/v1/models   # one replica's view (ListModels)
#
# Ports on the host (loopback only; change the addresses to publish):
#   50051  gRPC through nginx      9090  Prometheus      3000  Grafana
#   8080   HTTP/JSON through nginx (and the playground page at /)
# Inside the network each replica serves gRPC on 50051, HTTP/JSON on 8080
# and /metrics on 9464; nginx listens on 8080 (gRPC) and 8081 (HTTP).
# The replicas' admin service stays on each container's loopback; with the
# repository read-only its LoadCheckpoint answers FAILED_PRECONDITION (add
# versions on the host as above).
# deploy/README.md explains the rest (rolling out a checkpoint, scaling).
name: mugl

x-logging: &logging
  driver: json-file
  options:
    max-size: "10m"
    max-file: "3"

services:
  mugl:
    build:
      context: ../..
      dockerfile: deploy/docker/Dockerfile
    # The image's CMD serves one --checkpoint; here the replicas serve and
    # watch the model repository instead (the two flags exclude each other).
    command:
      - --model_repository=/repository
      # New, removed and relabelled versions are seen within this; a rollout
      # has converged on every replica after two intervals.
      - --model_repository_poll_interval_s=5
      # The latest version that loads, plus every labelled one (a canary
      # beside "stable").
      - --model_versions=1
      # Requests that name no model get "mugl", also once the repository
      # holds a second model.
      - --default_model=mugl
      - --address=0.0.0.0:50051
      - --http_address=0.0.0.0:8080
      - --admin_address=127.0.0.1:50052
      - --metrics_host=0.0.0.0
      - --metrics_port=9464
      - --drain_timeout_s=30
      - --max_connection_age_s=300
      - --model_threads=${MUGL_MODEL_THREADS:-2}
    volumes:
      - type: bind
        source: ${MUGL_REPOSITORY:-../../weights/repository}
        target: /repository
        read_only: true
        bind:
          # A missing folder is an error, not an empty repository.
          create_host_path: false
    deploy:
      replicas: ${MUGL_REPLICAS:-3}
      resources:
        limits:
          cpus: "2"
          memory: 1g
        reservations:
          memory: 512m
    # More than --drain_timeout_s, so `docker compose stop` lets admitted
    # calls finish before the SIGKILL.
    stop_signal: SIGTERM
    stop_grace_period: 40s
    healthcheck:
      test: ["CMD-SHELL", "mugl-client health --target 127.0.0.1:50051 --deadline 4 || exit 1"]
      interval: 10s
      timeout: 5s
      retries: 3
      start_period: 60s
    read_only: true
    tmpfs:
      - /tmp
    security_opt:
      - no-new-privileges:true
    cap_drop:
      - ALL
    restart: unless-stopped
    logging: *logging
    networks:
      - backend

  nginx:
    # 1.27.3 or later: "server ... resolve" re-resolves the replicas' name,
    # so `--scale` takes effect without restarting nginx.
    image: nginx:1.28-bookworm
    depends_on:
      mugl:
        condition: service_healthy
    environment:
      MUGL_LISTEN: "8080"
      MUGL_UPSTREAM_SERVERS: "server mugl:50051 resolve max_fails=1 fail_timeout=5s;"
      MUGL_HTTP_LISTEN: "8081"
      MUGL_HTTP_UPSTREAM_SERVERS: "server mugl:8080 resolve max_fails=1 fail_timeout=5s;"
      # Docker's embedded DNS; short validity so scaled replicas join soon.
      MUGL_RESOLVER: "resolver 127.0.0.11 valid=5s ipv6=off;"
    volumes:
      - type: bind
        source: ../nginx/mugl.conf.template
        target: /etc/nginx/templates/mugl.conf.template
        read_only: true
    ports:
      - "127.0.0.1:50051:8080"
      - "127.0.0.1:8080:8081"
    healthcheck:
      test: ["CMD-SHELL", "nginx -t -q || exit 1"]
      interval: 30s
      timeout: 5s
      retries: 3
    restart: unless-stopped
    logging: *logging
    networks:
      - backend

  prometheus:
    image: prom/prometheus:v2.55.1
    command:
      - --config.file=/etc/prometheus/prometheus.yml
      - --storage.tsdb.path=/prometheus
      - --storage.tsdb.retention.time=7d
    volumes:
      - type: bind
        source: ../prometheus/prometheus.yml
        target: /etc/prometheus/prometheus.yml
        read_only: true
      - type: volume
        source: prometheus-data
        target: /prometheus
    ports:
      - "127.0.0.1:9090:9090"
    restart: unless-stopped
    logging: *logging
    networks:
      - backend

  grafana:
    image: grafana/grafana:11.3.1
    depends_on:
      - prometheus
    environment:
      GF_SECURITY_ADMIN_USER: admin
      GF_SECURITY_ADMIN_PASSWORD: ${GRAFANA_ADMIN_PASSWORD:-change-me}
      GF_USERS_ALLOW_SIGN_UP: "false"
      GF_DASHBOARDS_DEFAULT_HOME_DASHBOARD_PATH: /etc/grafana/dashboards/mugl.json
    volumes:
      - type: bind
        source: ../grafana/provisioning
        target: /etc/grafana/provisioning
        read_only: true
      - type: bind
        source: ../grafana/dashboards
        target: /etc/grafana/dashboards
        read_only: true
      - type: volume
        source: grafana-data
        target: /var/lib/grafana
    ports:
      - "127.0.0.1:3000:3000"
    restart: unless-stopped
    logging: *logging
    networks:
      - backend

networks:
  backend: {}

volumes:
  prometheus-data: {}
  grafana-data: {}
