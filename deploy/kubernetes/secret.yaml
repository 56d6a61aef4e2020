# The shared token of the coordinator, the workers and clients. A TEMPLATE: replace the value
# before applying, or leave this file out of kustomization.yaml and create the Secret with
#   kubectl create secret generic mfprc-token --from-literal=token="$(openssl rand -hex 32)"
# Both daemons read it as a file (--token-file /etc/mfprc/token/token), never from the
# environment or the command line.
apiVersion: v1
kind: Secret
metadata:
  name: mfprc-token
  labels:
    app.kubernetes.io/name: mfprc
type: Opaque
stringData:
  token: REPLACE-ME-with-the-output-of-openssl-rand-hex-32
