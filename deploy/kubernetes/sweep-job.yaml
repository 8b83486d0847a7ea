# A sharded brunovsky sweep as a Kubernetes Indexed Job: pod k runs shard k of
# `completions` (JOB_COMPLETION_INDEX; Kubernetes does not tell the pods the
# count, so --shards repeats it: keep the two equal) and writes
# /out/shard-k.csv atomically to a volume all pods share. Then merge-job.yaml.
#
#   kubectl apply -f deploy/kubernetes/sweep-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/brunovsky-sweep
#   kubectl apply -f deploy/kubernetes/merge-job.yaml
#
# The image is any with the brunovsky binary on PATH (e.g. built from
# `cargo install --path crates/brunovsky-cli` into debian:bookworm-slim).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: brunovsky-sweep
spec:
  accessModes: ["ReadWriteMany"]   # shared by every shard pod and the merge
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: brunovsky-sweep
spec:
  completionMode: Indexed
  completions: 4          # the shard count: equal to --shards below
  parallelism: 4
  backoffLimit: 4         # a failed pod is retried with the same index
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: brunovsky:latest
          env:
            # set by the Job controller too; declared here so that $(...) below expands
            - name: JOB_COMPLETION_INDEX
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
          command: ["brunovsky"]
          args:
            - sweep
            - rmrc
            - --methods=jinv,dls
            - --q1=-pi..pi:101
            - --q2=-pi..pi:101
            - --targets=0,1;1,1
            - --shard=auto
            - --shards=4
            - --threads=1
            - --quiet
            - -o
            - /out/shard-$(JOB_COMPLETION_INDEX).csv
          resources:
            requests:
              cpu: "1"
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: brunovsky-sweep
