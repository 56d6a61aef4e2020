# Workers: stateless, one evaluation per CPU. Scale = cores: every replica runs `capacity`
# evaluations at once, and capacity is the container's CPU limit (MFPRC_CAPACITY from the
# downward API, rounded up to whole CPUs), so replicas x limits.cpu = cores in use. Keep
# requests.cpu = limits.cpu (each evaluation keeps a CPU busy for seconds) and scale with
#   kubectl scale deployment/mfprc-worker --replicas=N
# or with hpa.yaml. All replicas must run the coordinator's image: other builds are refused.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mfprc-worker
  labels:
    app.kubernetes.io/name: mfprc
    app.kubernetes.io/component: worker
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: mfprc
      app.kubernetes.io/component: worker
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 1
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: mfprc
        app.kubernetes.io/component: worker
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      # SIGTERM: stop taking work, finish running evaluations for up to --drain-timeout-s
      # (60), hand back the rest, deregister. The grace period leaves 30 s above the drain.
      terminationGracePeriodSeconds: 90
      automountServiceAccountToken: false
      enableServiceLinks: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: worker
          image: mfprc
          imagePullPolicy: IfNotPresent
          command: ["mfprc-worker"]
          args:
            - --coordinator
            - http://mfprc-coordinator:50051
            - --token-file
            - /etc/mfprc/token/token
            - --metrics-listen
            - 0.0.0.0:9090
            - --drain-timeout-s
            - "60"
            - --log-format
            - json
          env:
            - name: MFPRC_CAPACITY
              valueFrom:
                resourceFieldRef:
                  containerName: worker
                  resource: limits.cpu
                  divisor: "1"
            - name: MFPRC_WORKER_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
          ports:
            - name: metrics
              containerPort: 9090
              protocol: TCP
          # /healthz answers "ok" while the worker runs; it reconnects by itself while the
          # coordinator is away, so a coordinator restart does not restart workers. A worker
          # refused by the coordinator (token, build) exits and shows as CrashLoopBackOff.
          livenessProbe:
            httpGet:
              path: /healthz
              port: 9090
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          resources:
            # About 13 MiB of RSS per running evaluation at 10^6 steps plus a few MiB idle
            # (docs/cluster.md: 34 MiB during one full-length evaluation); the limit leaves
            # room for larger robots and study subjects. Raise cpu and memory together.
            requests:
              cpu: "2"
              memory: 256Mi
            limits:
              cpu: "2"
              memory: 512Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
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
            sizeLimit: 64Mi
