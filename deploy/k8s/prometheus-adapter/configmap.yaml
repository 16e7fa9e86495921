apiVersion: v1
kind: ConfigMap
metadata:
  name: adapter-config
  namespace: monitoring
data:
  config.yaml: |
    rules:
      # Per pod: the render work it holds (running + waiting), averaged over a minute so a
      # burst of short renders does not flap the replica count.
      - seriesQuery: 'sparseview_renders_in_flight{namespace!="",pod!=""}'
        resources:
          overrides:
            namespace:
              resource: namespace
            pod:
              resource: pod
        name:
          matches: "^sparseview_renders_in_flight$"
          as: "sparseview_renders_in_flight"
        metricsQuery: 'sum(avg_over_time(<<.Series>>{<<.LabelMatchers>>}[1m])) by (<<.GroupBy>>)'
