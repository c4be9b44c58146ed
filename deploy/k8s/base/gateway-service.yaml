# The address clients use (the gateway pods): mugl.<namespace>.svc:50051 for
# gRPC, mugl.<namespace>.svc:8080 for HTTP/JSON. An overlay may make it a
# LoadBalancer (overlays/example).
apiVersion: v1
kind: Service
metadata:
  name: mugl
  labels:
    app.kubernetes.io/name: mugl-gateway
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: mugl-gateway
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
