# Grafana datasource for the compose deployment: the Prometheus service.
apiVersion: 1
datasources:
  - name: Prometheus
    uid: mugl-prometheus
    type: prometheus
    access: proxy
    url: http://prometheus:9090
    isDefault: true
    editable: false
    jsonData:
      timeInterval: 5s
