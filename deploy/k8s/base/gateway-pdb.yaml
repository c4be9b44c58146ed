apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: mugl-gateway
  labels:
    app.kubernetes.io/name: mugl-gateway
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: mugl-gateway
