# The volume every pod of the render and the merge mounts at /parts: ReadWriteMany, so pods on
# different nodes share it (NFS, CephFS, a cloud file store); set storageClassName to yours.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: pathwave-parts
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 1Gi
