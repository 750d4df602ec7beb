# The API pods: validate, enqueue, answer GetJob/WatchJob/GetResult/CancelJob
# for any job from the shared state in Redis. They run no geometry.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: wavequad-api
  namespace: wavequad
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: wavequad-api
  template:
    metadata:
      labels:
        app.kubernetes.io/name: wavequad-api
        app.kubernetes.io/part-of: wavequad
    spec:
      # Watch streams get their last events before the pod goes.
      terminationGracePeriodSeconds: 45
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      containers:
        - name: api
          image: wavequad-server:latest
          args:
            - --listen=0.0.0.0:50051
            - --role=api
            - --queue=redis://wavequad-redis.wavequad.svc.cluster.local:6379/0
            - --queue-depth=256
            - --max-request-mb=64
            - --result-ttl=3600
            - --shutdown-grace=30
            - --log-format=json
          ports:
            - name: grpc
              containerPort: 50051
          # Ready only while the Remesher service is served (NOT_SERVING once
          # draining); alive while the process answers health at all.
          readinessProbe:
            grpc:
              port: 50051
              service: wavequad.v1.Remesher
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
            initialDelaySeconds: 10
            periodSeconds: 10
            failureThreshold: 3
          resources:
            requests:
              cpu: 250m
              memory: 256Mi
            limits:
              cpu: "1"
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
---
# Headless: DNS returns every ready API pod, so gRPC clients balance per call
# themselves (target dns:///wavequad-api.wavequad.svc.cluster.local:50051 with
# the round_robin policy) instead of pinning one long-lived HTTP/2
# connection to one pod behind a virtual IP.
apiVersion: v1
kind: Service
metadata:
  name: wavequad-api
  namespace: wavequad
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: wavequad-api
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      appProtocol: grpc
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: wavequad-api
  namespace: wavequad
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: wavequad-api
