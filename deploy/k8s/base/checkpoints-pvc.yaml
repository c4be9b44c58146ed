# The checkpoints: a volume every mugl-server pod mounts read-only at
# /models. Put the imported weights there (mugl-official-199.mugl) with a
# symbolic link current.mugl -> mugl-official-199.mugl (the Deployment's
# --checkpoint), and later checkpoints beside them (deploy/README.md,
# "Rolling out a checkpoint"). ReadOnlyMany needs a storage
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
