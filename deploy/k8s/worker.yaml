# The worker pods: take jobs from the Redis stream, run the pipeline, store
# results. One job per pod (--workers=1) so CPU requests match the work and
# KEDA's replica count is the number of jobs that can run at once.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: wavequad-worker
  namespace: wavequad
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: wavequad-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: wavequad-worker
        app.kubernetes.io/part-of: wavequad
    spec:
      # SIGTERM lets the running job finish for --shutdown-grace (600 s, the
      # --job-timeout of a job), then the process shuts down in order; the
      # extra 30 s cover that. A job killed anyway is rerun by another worker
      # after --queue-claim-timeout.
      terminationGracePeriodSeconds: 630
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      containers:
        - name: worker
          image: wavequad-server:latest
          args:
            - --listen=0.0.0.0:50051
            - --role=worker
            - --queue=redis://wavequad-redis.wavequad.svc.cluster.local:6379/0
            - --workers=1
            - --job-timeout=600
            - --shutdown-grace=600
            - --queue-claim-timeout=30
            - --queue-max-deliveries=3
            - --log-format=json
          ports:
            - name: grpc
              containerPort: 50051
          readinessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
          livenessProbe:
            grpc:
              port: 50051
            initialDelaySeconds: 10
            periodSeconds: 10
            failureThreshold: 3
          resources:
            requests:
              cpu: "1"
              memory: 2Gi
            limits:
              cpu: "2"
              memory: 4Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: wavequad-worker
  namespace: wavequad
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: wavequad-worker
---
# Scale workers on the queue: lagCount is the consumer group's lag (entries
# not yet handed to any worker, XINFO GROUPS; Redis 7), pendingEntriesCount
# the jobs running now. KEDA takes the larger, so a busy worker is not scaled
# away while nothing waits.
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: wavequad-worker
  namespace: wavequad
spec:
  scaleTargetRef:
    name: wavequad-worker
  minReplicaCount: 1
  maxReplicaCount: 20
  pollingInterval: 10
  cooldownPeriod: 300
  advanced:
    horizontalPodAutoscalerConfig:
      behavior:
        scaleDown:
          stabilizationWindowSeconds: 300
  triggers:
    - type: redis-streams
      metadata:
        address: wavequad-redis.wavequad.svc.cluster.local:6379
        stream: wavequad:queue
        consumerGroup: workers
        lagCount: "1"
        activationLagCount: "0"
    - type: redis-streams
      metadata:
        address: wavequad-redis.wavequad.svc.cluster.local:6379
        stream: wavequad:queue
        consumerGroup: workers
        pendingEntriesCount: "1"
