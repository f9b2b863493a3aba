# A render split over a Kubernetes Indexed Job: pod JOB_COMPLETION_INDEX of `completions`
# renders its share of the samples (pathwave render --part INDEX/COUNT) into the shared volume;
# merge-job.yaml joins the parts once this Job is complete. Change the scene and the render
# options in `args` (every pod must get the same ones), and `completions` (= COUNT) together
# with PARTS. A pod that is evicted or fails restarts from its checkpoint.
#
#   kubectl apply -f deploy/k8s/volume.yaml -f deploy/k8s/render-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/pathwave-render
#   kubectl apply -f deploy/k8s/merge-job.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: pathwave-render
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: render
          image: pathwave:latest
          env:
            - name: PARTS
              value: "4"
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -e
              i=$JOB_COMPLETION_INDEX
              mkdir -p /parts/checkpoints
              resume=""
              [ -f /parts/checkpoints/part-$i.exr ] && resume="--resume /parts/checkpoints/part-$i.exr"
              exec pathwave render /scenes/cornell.gltf --spp 1024 --width 1024 --height 1024 \
                --integrator path --seed 0 \
                --part "$i/$PARTS" --checkpoint /parts/checkpoints/part-$i.exr $resume \
                --output /parts/part-$i.exr
          resources:
            requests:
              cpu: "2"
          volumeMounts:
            - name: parts
              mountPath: /parts
      volumes:
        - name: parts
          persistentVolumeClaim:
            claimName: pathwave-parts
