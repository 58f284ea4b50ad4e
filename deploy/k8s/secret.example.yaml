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
---
# The coordinator's certificate (tls.crt, tls.key) and the CA that signed it
# (ca.crt), e.g. from cert-manager, or made by hand with openssl:
#   openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -days 3650 \
#     -subj "/CN=smectite CA" -keyout ca.key -out ca.crt
#   openssl req -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -subj /CN=smectite-coordinator \
#     -keyout tls.key -out tls.csr
#   openssl x509 -req -in tls.csr -CA ca.crt -CAkey ca.key -CAcreateserial -days 825 -out tls.crt \
#     -extfile <(echo subjectAltName=DNS:smectite-coordinator,DNS:smectite-coordinator.default.svc)
#   kubectl create secret generic smectite-tls --from-file=tls.crt --from-file=tls.key --from-file=ca.crt
apiVersion: v1
kind: Secret
metadata:
  name: smectite-tls
  labels: {app.kubernetes.io/name: smectite}
type: Opaque
stringData:
  tls.crt: replace-with-the-pem-certificate-chain
  tls.key: replace-with-the-pem-private-key
  ca.crt: replace-with-the-pem-ca-certificate
