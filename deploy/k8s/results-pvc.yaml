# The results folder every shard writes its own file into and the merge reads: a shared file
# system (ReadWriteMany: NFS, CephFS, EFS, Filestore...). One file per shard, so no two pods
# append to the same file (see docs/scale-out.md on locks over network file systems).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: simgrasp-results
  labels:
    app.kubernetes.io/name: simgrasp
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 10Gi
