# A physics batch as a Kubernetes Indexed Job: N pods (completions = parallelism = N), pod K runs
# shard K of N (`simgrasp batch --shard auto` reads JOB_COMPLETION_INDEX, which Kubernetes sets,
# and SIMGRASP_SHARD_COUNT below, which must equal completions) and writes
# /results/batch_K.jsonl. A failed pod is retried for its own index only (backoffLimitPerIndex);
# its results file resumes, so the retry runs the unfinished trials. Change N in all three places.
# Then, once `kubectl wait --for=condition=complete job/simgrasp-batch` returns, merge-job.yaml.
apiVersion: batch/v1
kind: Job
metadata:
  name: simgrasp-batch
  labels:
    app.kubernetes.io/name: simgrasp
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 2
  maxFailedIndexes: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: simgrasp
    spec:
      restartPolicy: Never
      containers:
        - name: batch
          image: simgrasp:0.1.0
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec simgrasp batch --scenes /opt/simgrasp/scenes --trials-per-scene 100 --seed 0
              --shard auto --jobs 1 --results /results/batch_${JOB_COMPLETION_INDEX}.jsonl
          env:
            - name: SIMGRASP_SHARD_COUNT
              value: "4"
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
            limits:
              memory: 2Gi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: simgrasp-results
