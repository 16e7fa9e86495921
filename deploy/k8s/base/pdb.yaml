apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: sparseview
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/component: render
