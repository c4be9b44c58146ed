# The model repository: a volume every mugl-server pod mounts read-only at
# /repository and watches (--model_repository): /repository/<model>/<version>/
# holds one .mugl checkpoint per version, /repository/<model>/labels names
# versions ("stable 3"). Fill it, add versions and move labels from a Job or
# pod that mounts it read-write (deploy/README.md, "Rolling out a checkpoint";
# docs/operations.md, "Rolling out and rolling back a checkpoint").
# ReadOnlyMany needs a storage class that offers it (NFS, CephFS, a cloud file
# store); on a single node ReadWriteOnce works as well.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: mugl-model-repository
  labels:
    app.kubernetes.io/name: mugl-model-repository
spec:
  accessModes:
    - ReadOnlyMany
  resources:
    requests:
      storage: 2Gi
