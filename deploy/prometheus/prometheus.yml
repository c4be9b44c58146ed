# Prometheus for the compose deployment (deploy/compose/compose.yaml): scrapes
# every mugl-server replica's /metrics (port 9464). The replicas are found by
# DNS: Docker's embedded DNS answers the service name "mugl" with one A record
# per replica, so `docker compose up --scale mugl=N` is picked up within
# refresh_interval. Each replica is its own target (instance="IP:9464"), which
# the Grafana dashboard uses for its per-replica panels.
global:
  scrape_interval: 5s
  evaluation_interval: 15s

scrape_configs:
  - job_name: mugl-server
    metrics_path: /metrics
    dns_sd_configs:
      - names: [mugl]
        type: A
        port: 9464
        refresh_interval: 10s
    relabel_configs:
      # "replica" = the container's address, shorter than instance.
      - source_labels: [__address__]
        regex: "([^:]+):.*"
        target_label: replica
        replacement: "$1"

  - job_name: prometheus
    static_configs:
      - targets: ["localhost:9090"]
