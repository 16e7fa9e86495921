apiVersion: apps/v1
kind: Deployment
metadata:
  name: sparseview
spec:
  replicas: 2
  revisionHistoryLimit: 5
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/component: render
  template:
    metadata:
      labels:
        app.kubernetes.io/component: render
      annotations:
        # Scraped by Prometheus; sparseview_renders_in_flight feeds the HPA through
        # prometheus-adapter (deploy/k8s/prometheus-adapter).
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      # Longer than the preStop sleep (5 s) plus --drain-timeout (30 s): in-flight renders finish.
      terminationGracePeriodSeconds: 45
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: sparseview
          image: sparseview:latest
          args:
            - serve
            - --data=/var/lib/sparseview
            - --host=0.0.0.0
            - --port=8080
            - --drain-timeout=30
          env:
            - name: SPARSEVIEW_REPLICA
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: SPARSEVIEW_TOKEN
              valueFrom:
                secretKeyRef:
                  name: sparseview
                  key: token
                  optional: true
            # Mesa's shader cache goes to the writable /tmp (the root file system is read-only).
            - name: MESA_SHADER_CACHE_DIR
              value: /tmp/mesa-shader-cache
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          # /healthz answers as soon as the server listens (the event loop lives); the startup
          # probe gives the GL start-up time before liveness counts.
          startupProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 2
            failureThreshold: 60
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          # /readyz: scenes indexed, GL context works, not draining (503 after SIGTERM).
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          lifecycle:
            # Endpoints are removed while this sleeps (kubernetes#67592): traffic stops arriving
            # before SIGTERM starts the drain.
            preStop:
              sleep:
                seconds: 5
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: scenes
              mountPath: /var/lib/sparseview
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: scenes
          persistentVolumeClaim:
            claimName: sparseview-scenes
        - name: tmp
          emptyDir:
            sizeLimit: 256Mi
