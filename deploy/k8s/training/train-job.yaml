# N = 2 ranks of mugl-train (data-parallel, docs/training.md "Distributed
# training"): an Indexed Job whose completion index is the RANK. Every rank
# reads the whole data file and trains its shard of each global batch
# (--batch-size is the global batch); only rank 0 writes (the run folder on
# the training volume) and, at the end, adds final.mugl to the model
# repository as the next version of model "mugl". A rank that fails fails
# the Job (backoffLimit 0): the others notice the lost connection and exit
# with an error; resume with --resume <last checkpoint>, with any N.
apiVersion: batch/v1
kind: Job
metadata:
  name: mugl-train
  labels:
    app.kubernetes.io/name: mugl-train
spec:
  completionMode: Indexed
  completions: 2
  parallelism: 2
  backoffLimit: 0
  ttlSecondsAfterFinished: 86400
  template:
    metadata:
      labels:
        app.kubernetes.io/name: mugl-train
    spec:
      subdomain: mugl-train  # the headless Service: mugl-train-<index>.mugl-train
      restartPolicy: Never
      # SIGTERM (the Job deleted, a node drained): every rank stops after the
      # same step and rank 0 saves a stopped-... checkpoint to resume from.
      terminationGracePeriodSeconds: 120
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: mugl-train
          # The project's image (deploy/docker/Dockerfile) carries
          # /usr/local/bin/mugl-train next to mugl-server.
          image: mugl-serve:dev
          imagePullPolicy: IfNotPresent
          command:
            - /usr/local/bin/mugl-train
          args:
            - --data=/training/data.train.h5
            - --out-dir=/training/runs/mugl-train
            - --threads=2
            - --batch-size=100
            - --epochs=200
            - --seed=1
            - --dist-connect-timeout=300
            - --dist-timeout=600
            - --repository=/repository
            - --model=mugl
          env:
            - name: WORLD_SIZE
              value: "2"
            - name: RANK
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
            - name: MASTER_ADDR
              value: mugl-train-0.mugl-train
            - name: MASTER_PORT
              value: "29500"
            - name: OMP_NUM_THREADS
              value: "2"
          ports:
            - name: rendezvous
              containerPort: 29500
          resources:
            requests:
              cpu: "2"
              memory: 4Gi
            limits:
              memory: 8Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop:
                - ALL
          volumeMounts:
            - name: training
              mountPath: /training
            - name: repository
              mountPath: /repository
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: training
          persistentVolumeClaim:
            claimName: mugl-training
        # The serving base's model repository (deploy/k8s/base), mounted
        # read-write here: its claim's storage must allow a writer next to
        # the servers' read-only mounts (ReadWriteMany, or ReadWriteOnce on
        # one node).
        - name: repository
          persistentVolumeClaim:
            claimName: mugl-model-repository
        - name: tmp
          emptyDir: {}
