# Who may reach a mugl-server pod: the gateway and other pods of this
# namespace on the gRPC and HTTP/JSON ports, Prometheus (a namespace named "monitoring") on
# the metrics port. Nothing else, and nobody on 50052: ModelAdmin listens on
# loopback and is reached with `kubectl exec POD -- mugl-client ...`
# (deploy/README.md).
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: mugl-server
  labels:
    app.kubernetes.io/name: mugl-server
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: mugl-server
  policyTypes:
    - Ingress
  ingress:
    - from:
        - podSelector: {}
      ports:
        - port: 50051
          protocol: TCP
        - port: 8080
          protocol: TCP
    - from:
        - namespaceSelector:
            matchLabels:
              kubernetes.io/metadata.name: monitoring
      ports:
        - port: 9464
          protocol: TCP
