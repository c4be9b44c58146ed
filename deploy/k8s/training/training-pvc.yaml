# The training volume every rank mounts: the data file all ranks read
# (/training/data.train.h5) and rank 0's run folder (/training/runs/...:
# checkpoints, .state sidecars, train.jsonl). ReadWriteMany needs a storage
# class that offers it (NFS, CephFS, a cloud file store); on one node
# ReadWriteOnce works as well.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: mugl-training
  labels:
    app.kubernetes.io/name: mugl-training
spec:
  accessModes:
    - ReadWriteMany
  resources:
    requests:
      storage: 10Gi
