# Joins the parts render-job.yaml wrote into /parts/merged.exr: the image one run over every
# sample writes, bit for bit (pathwave merge names any missing or overlapping range).
apiVersion: batch/v1
kind: Job
metadata:
  name: pathwave-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: pathwave:latest
          command: ["/bin/sh", "-c"]
          args:
            - exec pathwave merge /parts/part-*.exr --output /parts/merged.exr
          volumeMounts:
            - name: parts
              mountPath: /parts
      volumes:
        - name: parts
          persistentVolumeClaim:
            claimName: pathwave-parts
