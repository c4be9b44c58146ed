# The headless Service that gives each training pod a DNS name,
# <job>-<index>.<service> (the Job's pods set subdomain: mugl-train), so
# that MASTER_ADDR=mugl-train-0.mugl-train reaches rank 0, which hosts the
# rendezvous store on MASTER_PORT. publishNotReadyAddresses: the names exist
# as soon as the pods run (the pods have no readiness probe).
apiVersion: v1
kind: Service
metadata:
  name: mugl-train
  labels:
    app.kubernetes.io/name: mugl-train
spec:
  clusterIP: None
  publishNotReadyAddresses: true
  selector:
    app.kubernetes.io/name: mugl-train
  ports:
    - name: rendezvous
      port: 29500
      targetPort: 29500
