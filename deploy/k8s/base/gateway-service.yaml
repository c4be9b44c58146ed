# The address clients use: mugl.<namespace>.svc:50051 (the gateway pods).
# Only the gRPC port; an overlay may make it a LoadBalancer (overlays/example).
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
