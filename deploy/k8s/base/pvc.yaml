# The scene store every replica mounts: it must be ReadWriteMany (NFS, CephFS, Azure Files,
# EFS...). Set storageClassName to such a class where the cluster's default is not one.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: sparseview-scenes
spec:
  accessModes:
    - ReadWriteMany
  resources:
    requests:
      storage: 20Gi
