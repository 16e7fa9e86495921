# Scales on CPU (the renders are CPU-bound on llvmpipe) and on the render work each pod holds:
# sparseview_renders_in_flight (running + queued renders and transfers, GET /metrics), served to
# the HPA as a pods metric by prometheus-adapter (deploy/k8s/prometheus-adapter). The overlays set
# the target in-flight value per pod to the pod's render workers.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: sparseview
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: sparseview
  minReplicas: 2
  maxReplicas: 10
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
    - type: Pods
      pods:
        metric:
          name: sparseview_renders_in_flight
        target:
          type: AverageValue
          averageValue: "2"
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 0
      policies:
        - type: Pods
          value: 2
          periodSeconds: 60
    # Warm replicas (loaded scenes, compiled shaders) are kept through short dips.
    scaleDown:
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
