# wavequad behind a shared queue on one Docker host: Redis (AOF on), two API
# replicas and two workers. From the repository root:
#   docker compose -f deploy/docker-compose.yml up --build
# Clients reach the APIs on localhost:50051 and localhost:50052.
name: wavequad

x-server: &server
  build:
    context: ..
    dockerfile: deploy/Dockerfile
  image: wavequad-server:latest
  restart: unless-stopped
  depends_on:
    redis:
      condition: service_healthy

services:
  redis:
    image: redis:7.0-bookworm
    command: ["redis-server", "/usr/local/etc/redis/redis.conf"]
    volumes:
      - ./redis.conf:/usr/local/etc/redis/redis.conf:ro
      - redis-data:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

  api:
    <<: *server
    command:
      - --listen=0.0.0.0:50051
      - --role=api
      - --queue=redis://redis:6379/0
      - --queue-depth=64
      - --result-ttl=3600
      - --log-format=json
    ports:
      - "50051-50052:50051"
    deploy:
      replicas: 2
      resources:
        limits:
          cpus: "1"
          memory: 1g
    stop_grace_period: 30s

  worker:
    <<: *server
    command:
      - --listen=0.0.0.0:50051
      - --role=worker
      - --queue=redis://redis:6379/0
      - --workers=1
      - --job-timeout=600
      - --shutdown-grace=600
      - --queue-claim-timeout=30
      - --queue-max-deliveries=3
      - --log-format=json
    deploy:
      replicas: 2
      resources:
        limits:
          cpus: "2"
          memory: 4g
    # Covers --shutdown-grace: a stopped worker finishes its running job.
    stop_grace_period: 630s

volumes:
  redis-data:
