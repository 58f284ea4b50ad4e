# Workers: scale with `kubectl scale deployment/smectite-worker --replicas=N`.
# Each pod runs SMECTITE_SLOTS jobs at once and requests as many CPUs. A pod
# that is deleted gets SIGTERM and hands its leases back; a lost node's
# leases expire on the coordinator. Either way no job is lost.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: smectite-worker
  labels: {app.kubernetes.io/name: smectite, app.kubernetes.io/component: worker}
spec:
  replicas: 2
  selector:
    matchLabels: {app.kubernetes.io/name: smectite, app.kubernetes.io/component: worker}
  template:
    metadata:
      labels: {app.kubernetes.io/name: smectite, app.kubernetes.io/component: worker}
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      # Time for the worker to hand its leases back after SIGTERM.
      terminationGracePeriodSeconds: 60
      containers:
        - name: worker
          image: smectite:0.1.0
          # A Deployment restarts a pod that exits, so the worker never idles
          # out here (a day); scale the Deployment down instead.
          args:
            - worker
            - --coordinator
            - https://smectite-coordinator:8080
            - --slots
            - $(SMECTITE_SLOTS)
            - --idle-timeout
            - "86400"
          env:
            - name: SMECTITE_SLOTS
              value: "2"
            - name: SMECTITE_WORKER_TOKEN
              valueFrom: {secretKeyRef: {name: smectite-tokens, key: worker-token}}
            # The CA that signed the coordinator's certificate.
            - name: SMECTITE_CA_CERT
              value: /tls/ca.crt
          resources:
            # Keep the CPU request equal to SMECTITE_SLOTS.
            requests: {cpu: "2", memory: 1Gi}
            limits: {cpu: "2", memory: 4Gi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          # Model runs write their curves to a scratch directory.
          volumeMounts:
            - {name: scratch, mountPath: /tmp}
            - {name: ca, mountPath: /tls, readOnly: true}
      volumes:
        - name: scratch
          emptyDir: {}
        # Only the CA certificate: workers never see the server's key.
        - name: ca
          secret:
            secretName: smectite-tls
            items: [{key: ca.crt, path: ca.crt}]
