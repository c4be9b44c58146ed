# mugl-server pods. Numbers that belong together:
#   --drain_timeout_s=30 + preStop 5 s + 10 s margin = terminationGracePeriodSeconds 45
#   --model_threads=2 = requests.cpu 2 (the model's BLAS threads)
#   memory: from the measured RSS, 190 MB idle to 350 MB with a full queue
#     (deploy/README.md, "Sizing")
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mugl-server
  labels:
    app.kubernetes.io/name: mugl-server
    app.kubernetes.io/component: server
spec:
  # The HPA owns the count once it runs; this is the first rollout's.
  replicas: 2
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: mugl-server
  strategy:
    type: RollingUpdate
    rollingUpdate:
      # A new pod is ready (model loaded and warmed up) before an old one
      # starts draining.
      maxSurge: 1
      maxUnavailable: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: mugl-server
        app.kubernetes.io/component: server
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      automountServiceAccountToken: false
      terminationGracePeriodSeconds: 45
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: mugl-server
      containers:
        - name: mugl-server
          image: mugl-serve:dev
          imagePullPolicy: IfNotPresent
          args:
            # The model repository on the read-only volume, read at start
            # and every poll interval: every pod, old or new, serves what it
            # holds (deploy/README.md, "Rolling out a checkpoint"). A rollout
            # has converged on every pod after two intervals.
            - --model_repository=/repository
            - --model_repository_poll_interval_s=5
            # The latest version that loads, plus every labelled one (a
            # canary beside "stable").
            - --model_versions=1
            # Requests that name no model get "mugl", also once the
            # repository holds a second model.
            - --default_model=mugl
            - --address=0.0.0.0:50051
            # The HTTP/JSON API (docs/http.md), beside gRPC.
            - --http_address=0.0.0.0:8080
            # Loopback only: not reachable from the network at all.
            - --admin_address=127.0.0.1:50052
            - --metrics_host=0.0.0.0
            - --metrics_port=9464
            - --drain_timeout_s=30
            # Clients connected straight to pods (headless Service) close
            # their connection every 5 minutes, re-resolve and rebalance
            # onto new pods.
            - --max_connection_age_s=300
            - --max_connection_age_grace_s=30
            - --model_threads=2
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: http
              containerPort: 8080
              protocol: TCP
            - name: metrics
              containerPort: 9464
              protocol: TCP
          # Native gRPC probes (grpc.health.v1): SERVING once a version of
          # the default model is loaded and warmed up, NOT_SERVING before that and from the
          # start of the drain on. (The HTTP port's GET /readyz and /healthz
          # answer from the same state; one protocol probes both, since one
          # process serves both.)
          startupProbe:
            grpc:
              port: 50051
              service: mugl.v1.MotionGenerator
            periodSeconds: 2
            timeoutSeconds: 2
            # Up to 2 minutes to read, verify and warm up the repository's
            # versions (the default model's must be available).
            failureThreshold: 60
          readinessProbe:
            grpc:
              port: 50051
              service: mugl.v1.MotionGenerator
            periodSeconds: 5
            timeoutSeconds: 2
            successThreshold: 1
            failureThreshold: 1
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
            timeoutSeconds: 5
            # 60 s of failures before a restart: longer than a whole drain
            # (terminationGracePeriodSeconds), so a draining pod is never
            # restarted, and a busy one is not either.
            failureThreshold: 6
          lifecycle:
            preStop:
              # The pod is already out of the Service's endpoints; this lets
              # every gateway and client resolver see it before the server
              # stops admitting calls (then SIGTERM: drain up to 30 s).
              exec:
                command: ["sleep", "5"]
          resources:
            requests:
              cpu: "2"
              memory: 512Mi
            limits:
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: model-repository
              mountPath: /repository
              readOnly: true
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: model-repository
          persistentVolumeClaim:
            claimName: mugl-model-repository
            readOnly: true
        - name: tmp
          emptyDir:
            sizeLimit: 64Mi
