# The gateway is the entry point: anyone may reach its gRPC (8080) and
# HTTP/JSON (8081) ports.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: mugl-gateway
  labels:
    app.kubernetes.io/name: mugl-gateway
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: mugl-gateway
  policyTypes:
    - Ingress
  ingress:
    - ports:
        - port: 8080
          protocol: TCP
        - port: 8081
          protocol: TCP
