# An example overlay: its own namespace, the image from a registry, more
# headroom for the autoscaler, bigger pods, the gateway published through a
# cloud load balancer, and the storage class of the model repository volume.
#
#   kubectl apply -k deploy/k8s/overlays/example
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization

namespace: mugl-example

labels:
  - pairs:
      app.kubernetes.io/instance: mugl-example
    includeSelectors: false

resources:
  - namespace.yaml
  - ../../base

images:
  - name: mugl-serve
    newName: registry.example.com/mugl/mugl-serve
    newTag: "0.1.0"

patches:
  - path: server-hpa-patch.yaml
  - path: gateway-service-patch.yaml
  - path: model-repository-pvc-patch.yaml
  # Four model threads on four cores per pod (the CPU request and the flag
  # go together).
  - target:
      group: apps
      version: v1
      kind: Deployment
      name: mugl-server
    patch: |-
      - op: test
        path: /spec/template/spec/containers/0/args/12
        value: --model_threads=2
      - op: replace
        path: /spec/template/spec/containers/0/args/12
        value: --model_threads=4
      - op: replace
        path: /spec/template/spec/containers/0/resources/requests/cpu
        value: "4"
