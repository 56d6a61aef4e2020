# The coordinator: one replica (it is the single source of truth; two would each run every
# run's NSGA-II against their own database), its SQLite database on a PersistentVolumeClaim
# from volumeClaimTemplates, and a Service for workers and clients:
#   grpc    50051  workers (http://mfprc-coordinator:50051), `mfprc submit/watch/...`
#   metrics  9090  Prometheus text at /metrics (mfprc_queue_depth, mfprc_leases_active,
#                  mfprc_workers), "ok" at /healthz
apiVersion: v1
kind: Service
metadata:
  name: mfprc-coordinator
  labels:
    app.kubernetes.io/name: mfprc
    app.kubernetes.io/component: coordinator
spec:
  selector:
    app.kubernetes.io/name: mfprc
    app.kubernetes.io/component: coordinator
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: grpc
    - name: metrics
      port: 9090
      targetPort: metrics
      protocol: TCP
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: mfprc-coordinator
  labels:
    app.kubernetes.io/name: mfprc
    app.kubernetes.io/component: coordinator
spec:
  replicas: 1
  serviceName: mfprc-coordinator
  selector:
    matchLabels:
      app.kubernetes.io/name: mfprc
      app.kubernetes.io/component: coordinator
  template:
    metadata:
      labels:
        app.kubernetes.io/name: mfprc
        app.kubernetes.io/component: coordinator
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      # SIGTERM: health NOT_SERVING, no new leases, in-flight calls answered, database closed.
      # The same 30 s as TimeoutStopSec in deploy/systemd/mfprc-coordinator.service.
      terminationGracePeriodSeconds: 30
      automountServiceAccountToken: false
      # Service links would add MFPRC_COORDINATOR_* variables next to the daemons' own MFPRC_*.
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: coordinator
          image: mfprc
          imagePullPolicy: IfNotPresent
          command: ["mfprc-coordinator"]
          args:
            - --listen
            - 0.0.0.0:50051
            - --metrics-listen
            - 0.0.0.0:9090
            - --database
            - /var/lib/mfprc/coordinator.sqlite
            - --token-file
            - /etc/mfprc/token/token
            - --log-format
            - json
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: metrics
              containerPort: 9090
              protocol: TCP
          # grpc.health.v1 service "": SERVING while healthy, NOT_SERVING while the driver is
          # stalled or shutting down. Health answers without the token. Native gRPC probes
          # need Kubernetes >= 1.24 and a plaintext port: with --tls-cert, use an exec probe
          # (`mfprc health --coordinator https://127.0.0.1:50051 --tls-ca ...`) instead.
          startupProbe:
            # Restoring unfinished runs from the database happens before serving.
            grpc:
              port: 50051
            periodSeconds: 2
            failureThreshold: 150
          readinessProbe:
            grpc:
              port: 50051
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 3
          resources:
            # Scheduling, NSGA-II and SQLite: 120-220 us of CPU per evaluation (docs/cluster.md).
            requests:
              cpu: 250m
              memory: 256Mi
            limits:
              cpu: "1"
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: data
              mountPath: /var/lib/mfprc
            - name: token
              mountPath: /etc/mfprc/token
              readOnly: true
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: token
          secret:
            secretName: mfprc-token
            defaultMode: 0400
        - name: tmp
          emptyDir:
            sizeLimit: 256Mi
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
