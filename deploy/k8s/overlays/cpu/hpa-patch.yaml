# Two render workers per pod: scale out when more than two renders wait or run per pod.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: sparseview
spec:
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
