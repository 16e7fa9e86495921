# sparseview on CPU nodes (Mesa llvmpipe): kubectl apply -k deploy/k8s/overlays/cpu
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../../base
labels:
  - pairs:
      app.kubernetes.io/variant: cpu
    includeSelectors: false
patches:
  - path: deployment-patch.yaml
  - path: hpa-patch.yaml
