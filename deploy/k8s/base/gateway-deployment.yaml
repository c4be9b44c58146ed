# The gateway: nginx balancing every gRPC call (port 8080) and every HTTP/JSON
# request (port 8081) over the mugl-server pods
# (deploy/nginx/mugl.conf.template, carried by the mugl-gateway-nginx
# ConfigMap). It re-resolves the headless Service every 5 s, so new pods
# join, and draining or deleted ones leave, without a reload.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mugl-gateway
  labels:
    app.kubernetes.io/name: mugl-gateway
    app.kubernetes.io/component: gateway
spec:
  replicas: 2
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: mugl-gateway
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: mugl-gateway
        app.kubernetes.io/component: gateway
    spec:
      automountServiceAccountToken: false
      # nginx finishes the calls in flight on SIGQUIT (graceful); streams can
      # last as long as a server's drain.
      terminationGracePeriodSeconds: 45
      securityContext:
        runAsNonRoot: true
        runAsUser: 101
        runAsGroup: 101
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: mugl-gateway
      containers:
        - name: nginx
          # 1.27.3 or later for "server ... resolve"; the unprivileged image
          # runs as uid 101 and renders /etc/nginx/templates/*.template with
          # envsubst at start.
          image: nginxinc/nginx-unprivileged:1.28-bookworm
          imagePullPolicy: IfNotPresent
          env:
            - name: POD_NAMESPACE
              valueFrom:
                fieldRef:
                  fieldPath: metadata.namespace
            - name: MUGL_LISTEN
              value: "8080"
            - name: MUGL_UPSTREAM_SERVERS
              value: "server mugl-server.$(POD_NAMESPACE).svc.cluster.local:50051 resolve max_fails=1 fail_timeout=5s;"
            - name: MUGL_HTTP_LISTEN
              value: "8081"
            - name: MUGL_HTTP_UPSTREAM_SERVERS
              value: "server mugl-server.$(POD_NAMESPACE).svc.cluster.local:8080 resolve max_fails=1 fail_timeout=5s;"
            - name: MUGL_RESOLVER
              value: "resolver kube-dns.kube-system.svc.cluster.local valid=5s ipv6=off;"
          ports:
            - name: grpc
              containerPort: 8080
              protocol: TCP
            - name: http
              containerPort: 8081
              protocol: TCP
          readinessProbe:
            # Through nginx to a replica's health: ready when some replica
            # serves.
            grpc:
              port: 8080
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          livenessProbe:
            tcpSocket:
              port: grpc
            periodSeconds: 10
            failureThreshold: 3
          lifecycle:
            preStop:
              exec:
                command: ["sleep", "5"]
          resources:
            requests:
              cpu: 250m
              memory: 64Mi
            limits:
              memory: 256Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: template
              mountPath: /etc/nginx/templates
              readOnly: true
            - name: conf
              mountPath: /etc/nginx/conf.d
            - name: cache
              mountPath: /var/cache/nginx
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: template
          configMap:
            name: mugl-gateway-nginx
        - name: conf
          emptyDir:
            sizeLimit: 1Mi
        - name: cache
          emptyDir:
            sizeLimit: 64Mi
        - name: tmp
          emptyDir:
            sizeLimit: 64Mi
