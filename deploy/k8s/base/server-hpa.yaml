# Scale on CPU: the model uses its two cores while there is work, so CPU
# utilisation follows the offered load (see deploy/README.md, "Scaling").
# Scale down slowly: a leaving pod drains for up to 30 s.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: mugl-server
  labels:
    app.kubernetes.io/name: mugl-server
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: mugl-server
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 30
      policies:
        - type: Pods
          value: 2
          periodSeconds: 60
    scaleDown:
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
