# Headless: DNS answers mugl-server.<namespace>.svc with the address of every
# ready pod, so the gateway (nginx, "server ... resolve") and in-cluster gRPC
# clients with the round_robin policy reach each pod directly instead of one
# kube-proxy connection per client. Readiness (health SERVING) decides who is
# listed: a draining pod drops out at once. No port for ModelAdmin (50052):
# it listens on each pod's loopback only.
apiVersion: v1
kind: Service
metadata:
  name: mugl-server
  labels:
    app.kubernetes.io/name: mugl-server
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: mugl-server
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
    - name: http
      port: 8080
      targetPort: http
      protocol: TCP
      appProtocol: http
    - name: metrics
      port: 9464
      targetPort: metrics
      protocol: TCP
