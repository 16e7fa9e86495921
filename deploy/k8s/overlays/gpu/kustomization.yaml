# sparseview on NVIDIA GPU nodes (EGL through glvnd): kubectl apply -k deploy/k8s/overlays/gpu
# Needs the NVIDIA device plugin (or GPU operator) and its container runtime on those nodes.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../../base
labels:
  - pairs:
      app.kubernetes.io/variant: gpu
    includeSelectors: false
patches:
  - path: deployment-patch.yaml
  - path: hpa-patch.yaml
