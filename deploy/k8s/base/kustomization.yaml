# mugl-serve on Kubernetes, the base: mugl-server pods behind an nginx
# gateway (gRPC and HTTP/JSON, balanced per call), with probes, drain, disruption budget,
# autoscaling and network policy. deploy/README.md explains the choices;
# overlays/example shows how to adapt it.
#
#   kubectl apply -k deploy/k8s/overlays/example
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization

labels:
  - pairs:
      app.kubernetes.io/part-of: mugl-serve
    includeSelectors: false

resources:
  - model-repository-pvc.yaml
  - server-deployment.yaml
  - server-service.yaml
  - server-pdb.yaml
  - server-hpa.yaml
  - server-networkpolicy.yaml
  - gateway-configmap.yaml
  - gateway-deployment.yaml
  - gateway-service.yaml
  - gateway-pdb.yaml
  - gateway-networkpolicy.yaml
