# cylstereo batch as a Kubernetes Indexed Job: 4 pods, pod i renders the photos at list
# positions k with k mod 4 = i (its JOB_COMPLETION_INDEX). `--shards` must equal
# `completions`: Kubernetes gives each pod its index but not the count.
# A pod whose photos partly fail exits 1 and is retried (backoffLimitPerIndex, Kubernetes
# >= 1.29); the retry skips the photos already complete and tries only the failed ones again.
# Build and push the image first: `docker build -t REGISTRY/cylstereo:0.1.0 .` and set `image`.
apiVersion: batch/v1
kind: Job
metadata:
  name: cylstereo-batch
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: cylstereo
          image: cylstereo:0.1.0
          args: ["/data/photos", "-o", "/data/stereo", "--shards", "4"]
          resources:
            # An 8K photo peaks near 3 GB (docs/scale.md); 2 CPUs is what the timings assume.
            requests: { cpu: "2", memory: 4Gi }
            limits: { memory: 6Gi }
            # On a GPU node pool, add:  limits: { nvidia.com/gpu: 1 }
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: cylstereo-data
