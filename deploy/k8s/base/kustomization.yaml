# sparseview on Kubernetes: replicas sharing one ReadWriteMany scene volume. Not used alone: an
# overlay (overlays/cpu or overlays/gpu) sets the resources. Checked offline by ctest
# (deploy_kustomize, deploy_k8s_schema, deploy_yamllint).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/name: sparseview
    includeSelectors: true
resources:
  - pvc.yaml
  - deployment.yaml
  - service.yaml
  - pdb.yaml
  - hpa.yaml
