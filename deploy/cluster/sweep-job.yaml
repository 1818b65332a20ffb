# Written by `swarm cluster --shards 10 --image swarm:latest -- calibrate`.
# Every pod runs one slice of the grid into the shared claim; when all have completed,
#   kubectl wait --for=condition=complete job/swarm-sweep --timeout=24h
#   kubectl apply -f deploy/cluster/sweep-merge.yaml
# joins them into /out/sweep (the same files as the sweep on one machine).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: swarm-sweep-out
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 1Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: swarm-sweep
spec:
  completionMode: Indexed
  completions: 10
  parallelism: 10
  backoffLimit: 6
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: swarm:latest
          command: ["sh", "-c", "exec swarm calibrate --shard \"$JOB_COMPLETION_INDEX/10\" --out /out/shards"]
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: swarm-sweep-out
