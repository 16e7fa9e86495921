# Any replica can serve any scene (one shared store). For scene-affine routing put a consistent
# hash on the scene path segment in front (deploy/nginx/sparseview.conf is the nginx form).
apiVersion: v1
kind: Service
metadata:
  name: sparseview
spec:
  selector:
    app.kubernetes.io/component: render
  ports:
    - name: http
      port: 8080
      targetPort: http
      protocol: TCP
