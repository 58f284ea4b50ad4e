# The coordinator: exactly one pod (SQLite has one writer), its database on a
# persistent volume, reachable in the cluster as https://smectite-coordinator:8080
# with the certificate of the smectite-tls Secret (see secret.example.yaml).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: smectite-db
  labels: {app.kubernetes.io/name: smectite, app.kubernetes.io/component: coordinator}
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 5Gi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: smectite-coordinator
  labels: {app.kubernetes.io/name: smectite, app.kubernetes.io/component: coordinator}
spec:
  replicas: 1
  # Recreate, not RollingUpdate: two pods must never open the database at once.
  strategy:
    type: Recreate
  selector:
    matchLabels: {app.kubernetes.io/name: smectite, app.kubernetes.io/component: coordinator}
  template:
    metadata:
      labels: {app.kubernetes.io/name: smectite, app.kubernetes.io/component: coordinator}
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      terminationGracePeriodSeconds: 30
      containers:
        - name: coordinator
          image: smectite:0.1.0
          args: [serve, --db, /data/smectite.db, --listen, "0.0.0.0:8080",
                 --tls-cert, /tls/tls.crt, --tls-key, /tls/tls.key]
          env:
            - name: SMECTITE_USER_TOKEN
              valueFrom: {secretKeyRef: {name: smectite-tokens, key: user-token}}
            - name: SMECTITE_WORKER_TOKEN
              valueFrom: {secretKeyRef: {name: smectite-tokens, key: worker-token}}
          ports:
            - {name: https, containerPort: 8080}
          readinessProbe:
            httpGet: {path: /healthz, port: https, scheme: HTTPS}
            periodSeconds: 10
          # /healthz probes a write: 503 while the volume is full or read-only,
          # which a restart would not mend, so liveness only asks for the port.
          livenessProbe:
            tcpSocket: {port: https}
            initialDelaySeconds: 10
            periodSeconds: 30
          resources:
            requests: {cpu: 250m, memory: 256Mi}
            limits: {memory: 1Gi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: db, mountPath: /data}
            # SQLite's temporary files (the root file system is read-only).
            - {name: tmp, mountPath: /tmp}
            - {name: tls, mountPath: /tls, readOnly: true}
      volumes:
        - name: db
          persistentVolumeClaim: {claimName: smectite-db}
        - name: tmp
          emptyDir: {}
        - name: tls
          secret:
            secretName: smectite-tls
            items: [{key: tls.crt, path: tls.crt}, {key: tls.key, path: tls.key}]
            defaultMode: 0440
---
apiVersion: v1
kind: Service
metadata:
  name: smectite-coordinator
  labels: {app.kubernetes.io/name: smectite, app.kubernetes.io/component: coordinator}
spec:
  selector: {app.kubernetes.io/name: smectite, app.kubernetes.io/component: coordinator}
  ports:
    - {name: https, port: 8080, targetPort: https}
