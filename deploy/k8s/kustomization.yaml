# kubectl apply -k deploy/k8s  (after creating the smectite-tokens and smectite-tls Secrets)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - coordinator.yaml
  - worker.yaml
