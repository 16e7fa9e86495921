# Requests = limits (Guaranteed QoS: no CPU stolen by neighbours, no memory overcommit), and
# llvmpipe's threads = the CPU limit (it defaults to the node's core count, Mesa's LP_NUM_THREADS).
# Memory: --max-scene-memory plus the fixed overhead that bench/serve_memory.sh measures
# (README, "Deploy").
apiVersion: apps/v1
kind: Deployment
metadata:
  name: sparseview
spec:
  template:
    spec:
      containers:
        - name: sparseview
          args:
            - serve
            - --data=/var/lib/sparseview
            - --host=0.0.0.0
            - --port=8080
            - --drain-timeout=30
            - --threads=2
            - --render-workers=2
            - --max-scene-memory=1024
          env:
            - name: LP_NUM_THREADS
              value: "2"
          resources:
            requests:
              cpu: "2"
              memory: 1536Mi
            limits:
              cpu: "2"
              memory: 1536Mi
