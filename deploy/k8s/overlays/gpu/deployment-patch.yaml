# One GPU per pod, in limits only (extended resources cannot be overcommitted; the request
# follows the limit). The toleration admits the pod to nodes tainted for GPU work, the node
# selector (NVIDIA GPU feature discovery's label) keeps it off nodes without one.
# NVIDIA_DRIVER_CAPABILITIES must include graphics, or the toolkit does not mount the EGL driver.
# NVIDIA_VISIBLE_DEVICES is left to the device plugin: set to "all" here, it would hand the pod
# every GPU of the node, not the one allocated to it.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: sparseview
spec:
  template:
    spec:
      nodeSelector:
        nvidia.com/gpu.present: "true"
      tolerations:
        - key: nvidia.com/gpu
          operator: Exists
          effect: NoSchedule
      containers:
        - name: sparseview
          args:
            - serve
            - --data=/var/lib/sparseview
            - --host=0.0.0.0
            - --port=8080
            - --drain-timeout=30
            - --threads=4
            - --render-workers=4
            - --max-scene-memory=4096
          env:
            - name: SPARSEVIEW_GL
              value: egl
            - name: NVIDIA_DRIVER_CAPABILITIES
              value: graphics,utility,compute
          resources:
            requests:
              cpu: "4"
              memory: 5Gi
            limits:
              cpu: "4"
              memory: 5Gi
              nvidia.com/gpu: 1
