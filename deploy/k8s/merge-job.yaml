# The merge after deploy/k8s/batch-indexed-job.yaml has completed: every shard's results file
# into one report (JSON, Markdown, JUnit) in /results, gated against a baseline when one is given
# (exit 1 on a regression: the Job fails). Kubernetes has no dependency between Jobs; run it after
#   kubectl wait --for=condition=complete job/simgrasp-batch --timeout=24h
# (deploy/k8s/run does both).
apiVersion: batch/v1
kind: Job
metadata:
  name: simgrasp-merge
  labels:
    app.kubernetes.io/name: simgrasp
spec:
  backoffLimit: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: simgrasp
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: simgrasp:0.1.0
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec simgrasp merge /results/batch_*.jsonl --json /results/report.json
              --markdown /results/report.md --junit /results/report.xml
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: simgrasp-results
