# Voluntary disruptions (node drains, upgrades) take one pod at a time; each
# drains its calls before it stops (see the Deployment).
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: mugl-server
  labels:
    app.kubernetes.io/name: mugl-server
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: mugl-server
