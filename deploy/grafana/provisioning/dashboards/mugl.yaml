# Grafana dashboard provider: loads deploy/grafana/dashboards/*.json, mounted
# at /etc/grafana/dashboards by deploy/compose/compose.yaml.
apiVersion: 1
providers:
  - name: mugl
    folder: mugl-serve
    type: file
    disableDeletion: true
    allowUiUpdates: false
    updateIntervalSeconds: 30
    options:
      path: /etc/grafana/dashboards
      foldersFromFilesStructure: false
