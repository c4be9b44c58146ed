apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: mugl-server
spec:
  minReplicas: 3
  maxReplicas: 20
