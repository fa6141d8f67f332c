# kubectl apply -k docker/k8s
# First create the Secrets pocketd-tls and pocketd-tokens (docs/deployment.md).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - networkpolicy.yaml
