# Optional (not in kustomization.yaml's default resources): scale the workers on the number
# of jobs waiting for a worker, the coordinator's gauge mfprc_queue_depth.
#
# Needs Prometheus scraping the coordinator (the pod annotations, or a ServiceMonitor) and
# prometheus-adapter serving two of its gauges through the external metrics API, e.g. in the
# adapter's config (`externalRules:`; in its Helm chart's values: `rules.external:`):
#   - seriesQuery: 'mfprc_queue_depth'
#     resources: {overrides: {namespace: {resource: namespace}}}
#     name: {as: "mfprc_queue_depth"}
#     metricsQuery: 'max(<<.Series>>{<<.LabelMatchers>>})'
#   - seriesQuery: 'mfprc_leases_active'
#     resources: {overrides: {namespace: {resource: namespace}}}
#     name: {as: "mfprc_leases_active"}
#     metricsQuery: 'max(<<.Series>>{<<.LabelMatchers>>})'
# Check: kubectl get --raw /apis/external.metrics.k8s.io/v1beta1/namespaces/default/mfprc_queue_depth
#
# With two metrics the HPA takes the larger proposal. averageValue = the workers' capacity
# (limits.cpu in worker.yaml, 2):
#   mfprc_queue_depth   (jobs waiting for a worker): ceil(waiting / 2) replicas;
#   mfprc_leases_active (jobs running): ceil(running / 2), which keeps the busy replicas,
#                       since the queue reads 0 as soon as every job is leased.
# Between generations both fall to 0 (NSGA-II waits for the whole generation), so scale-down
# waits 10 minutes; a worker scaled down hands its running jobs back (nothing is lost).
# Not applied to a cluster here: validated by tests/deploy.rs only.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: mfprc-worker
  labels:
    app.kubernetes.io/name: mfprc
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: mfprc-worker
  minReplicas: 1
  maxReplicas: 16
  metrics:
    - type: External
      external:
        metric:
          name: mfprc_queue_depth
        target:
          type: AverageValue
          averageValue: "2"
    - type: External
      external:
        metric:
          name: mfprc_leases_active
        target:
          type: AverageValue
          averageValue: "2"
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 30
      policies:
        - type: Pods
          value: 4
          periodSeconds: 60
    scaleDown:
      stabilizationWindowSeconds: 600
      policies:
        - type: Pods
          value: 1
          periodSeconds: 120
