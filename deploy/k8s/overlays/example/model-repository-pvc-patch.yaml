apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: mugl-model-repository
spec:
  storageClassName: nfs-client
