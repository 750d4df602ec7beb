# Redis for the queue: one replica with its AOF on a persistent volume. The
# redis.conf below is deploy/redis.conf verbatim (tests/queue/deploy_test.cpp
# checks that they agree).
apiVersion: v1
kind: ConfigMap
metadata:
  name: wavequad-redis
  namespace: wavequad
data:
  redis.conf: |
    # Redis for the wavequad queue (docker-compose.yml and k8s/redis.yaml mount it).
    # The queue stream, job states, requests and results all live here, so the
    # configuration favours not losing anything over raw write speed: jobs are
    # minutes long, and a few writes per job per second are cheap to fsync.
    bind 0.0.0.0
    port 6379
    # Reachable only on the compose network / through the cluster Service; put a
    # NetworkPolicy (or requirepass plus an ACL) in front of it in production.
    protected-mode no
    dir /data

    # Every write is appended and fsynced before Redis answers: a job accepted by
    # the API (CreateJob returned) survives a crash or restart of Redis.
    appendonly yes
    appendfsync always
    aof-use-rdb-preamble yes
    auto-aof-rewrite-percentage 100
    auto-aof-rewrite-min-size 64mb
    # The AOF is the persistence; no extra RDB snapshots.
    save ""

    # Evicting keys would silently drop queued jobs: refuse writes instead (the
    # API then answers UNAVAILABLE). Size maxmemory to queue depth x request size
    # plus result TTL x result rate.
    maxmemory 2gb
    maxmemory-policy noeviction

    # Requests and results are up to tens of MB each.
    proto-max-bulk-len 512mb
    client-output-buffer-limit normal 0 0 0
    timeout 0
    tcp-keepalive 60
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: wavequad-redis
  namespace: wavequad
spec:
  serviceName: wavequad-redis
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: wavequad-redis
  template:
    metadata:
      labels:
        app.kubernetes.io/name: wavequad-redis
        app.kubernetes.io/part-of: wavequad
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 999
        fsGroup: 999
      containers:
        - name: redis
          image: redis:7.0-bookworm
          command: ["redis-server", "/etc/redis/redis.conf"]
          ports:
            - name: redis
              containerPort: 6379
          readinessProbe:
            exec:
              command: ["redis-cli", "ping"]
            periodSeconds: 5
          livenessProbe:
            tcpSocket:
              port: redis
            initialDelaySeconds: 10
            periodSeconds: 10
          resources:
            requests:
              cpu: 250m
              memory: 2560Mi
            limits:
              cpu: "1"
              memory: 3Gi
          volumeMounts:
            - name: config
              mountPath: /etc/redis
            - name: data
              mountPath: /data
      volumes:
        - name: config
          configMap:
            name: wavequad-redis
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
---
apiVersion: v1
kind: Service
metadata:
  name: wavequad-redis
  namespace: wavequad
spec:
  selector:
    app.kubernetes.io/name: wavequad-redis
  ports:
    - name: redis
      port: 6379
      targetPort: redis
