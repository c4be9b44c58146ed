apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: mugl-checkpoints
spec:
  storageClassName: nfs-client
