# The two bearer tokens. Do not commit real ones; create the Secret with
#   kubectl create secret generic smectite-tokens \
#     --from-literal=user-token="$(head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n')" \
#     --from-literal=worker-token="$(head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n')"
# or edit and apply this file.
apiVersion: v1
kind: Secret
metadata:
  name: smectite-tokens
  labels: {app.kubernetes.io/name: smectite}
type: Opaque
stringData:
  user-token: replace-with-a-random-token
  worker-token: replace-with-another-random-token
