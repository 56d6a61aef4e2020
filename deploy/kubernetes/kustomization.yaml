# kubectl apply -k deploy/kubernetes      (kubectl >= 1.24; docs/deploy.md)
# Before applying: put a real token into secret.yaml (or create the Secret yourself and
# remove secret.yaml below), and point `images` at the registry you pushed the image to.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization

# namespace: mfprc

labels:
  - pairs:
      app.kubernetes.io/part-of: mfprc
    includeSelectors: false

resources:
  - secret.yaml
  - coordinator.yaml
  - worker.yaml
  # Not in the default set: needs prometheus-adapter serving the external metric
  # mfprc_queue_depth (see hpa.yaml). Uncomment to scale workers on the queue.
  # - hpa.yaml

# The manifests name the image `mfprc` (built from deploy/docker/Dockerfile).
images:
  - name: mfprc
    newName: mfprc
    newTag: latest
