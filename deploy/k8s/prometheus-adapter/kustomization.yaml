# The prometheus-adapter rule that serves sparseview_renders_in_flight to the HPA as a pods metric
# (custom.metrics.k8s.io). Apply into the adapter's namespace, or copy `rules` into the Helm
# chart's values (rules.custom). Checked offline by ctest (deploy_k8s_schema).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - configmap.yaml
