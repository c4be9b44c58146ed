# The checkpoints: a volume every mugl-server pod mounts read-only at
# /models. Put the imported weights there as mugl-official-199.mugl (the
# --checkpoint of the Deployment) and later checkpoints beside it (see
# deploy/README.md, "Rolling out a checkpoint"). ReadOnlyMany needs a storage
# class that offers it (NFS, CephFS, a cloud file store); on a single node
# ReadWriteOnce works as well.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: mugl-checkpoints
  labels:
    app.kubernetes.io/name: mugl-checkpoints
spec:
  accessModes:
    - ReadOnlyMany
  resources:
    requests:
      storage: 2Gi
