# Four render workers per pod (one GPU): scale out beyond four renders in flight per pod. CPU
# says little about a GPU pod's load, so only the in-flight metric counts.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: sparseview
spec:
  metrics:
    - type: Pods
      pods:
        metric:
          name: sparseview_renders_in_flight
        target:
          type: AverageValue
          averageValue: "4"
