# Data-parallel training of a MUGL checkpoint on Kubernetes: an Indexed Job
# of N mugl-train pods (rank = completion index) that find rank 0 through a
# headless Service, read the data from a shared volume and, from rank 0,
# publish the final checkpoint into the model repository as its next
# version, which the mugl-server pods of deploy/k8s/base then pick up.
# docs/training.md ("Distributed training") and deploy/README.md
# ("Distributed training job") explain it.
#
#   kubectl apply -k deploy/k8s/training      # in the serving namespace
#
# N is set in three places that must agree (the validator checks):
# parallelism, completions and WORLD_SIZE in train-job.yaml.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization

labels:
  - pairs:
      app.kubernetes.io/part-of: mugl-serve
    includeSelectors: false

resources:
  - training-pvc.yaml
  - train-service.yaml
  - train-job.yaml
