# Clients outside the cluster reach the gateway (gRPC on 50051, HTTP/JSON on
# 8080; the admin service is on each pod's loopback and has no Service port
# anywhere).
apiVersion: v1
kind: Service
metadata:
  name: mugl
spec:
  type: LoadBalancer
