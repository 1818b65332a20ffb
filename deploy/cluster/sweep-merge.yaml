# Written by `swarm cluster --shards 10 --image swarm:latest -- calibrate`.
# Joins the shards of job/swarm-sweep in the shared claim into /out/sweep.
apiVersion: batch/v1
kind: Job
metadata:
  name: swarm-sweep-merge
spec:
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: swarm:latest
          command: ["swarm", "calibrate", "--merge", "/out/shards", "--out", "/out/sweep"]
          volumeMounts:
            - name: out
              mountPath: /out
      volumes:
        - name: out
          persistentVolumeClaim:
            claimName: swarm-sweep-out
