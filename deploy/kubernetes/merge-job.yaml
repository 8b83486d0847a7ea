# The merge of deploy/kubernetes/sweep-job.yaml's shards, applied once that Job
# is complete (`kubectl wait --for=condition=complete job/brunovsky-sweep`):
# /out/shard-*.csv -> /out/sweep.csv, byte-identical to the unsharded run's -o
# file. It fails (exit 2, one line in `kubectl logs job/brunovsky-merge`) on a
# missing, duplicated or foreign shard.
apiVersion: batch/v1
kind: Job
metadata:
  name: brunovsky-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: brunovsky:latest
          command: ["sh", "-c", "exec brunovsky sweep merge /out/shard-*.csv -o /out/sweep.csv"]
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: brunovsky-sweep
