# softroom for a hospital's network (issue 21; docs/decisions/workers.md): two server replicas
# of two worker processes each, behind nginx, sharing PostgreSQL and Redis.
#
#   browser ──https/wss──> proxy (nginx: TLS, WebSocket upgrade; deploy/nginx/softroom.conf)
#                            ├─ /, /api, /ws ──> any worker (each answers REST for any room and
#                            │                   tells a client where its room is: SPEC §1.7)
#                            └─ /w/<replica>-<worker>/ ──> that one worker (where rooms live)
#   server1, server2 ──> db (PostgreSQL: rooms, checkpoints, accounts, recordings)
#                    └─> redis (which worker serves which room, the workers' heartbeats)
#
# Start:  put the certificate and key for SOFTROOM_DOMAIN in deploy/certs (fullchain.pem,
#         privkey.pem: deploy/README.md), then  SOFTROOM_DOMAIN=sim.example.org docker compose up -d
# Secrets: SOFTROOM_ADMIN_TOKEN is the operator's credential (unset, server1 prints one at its
# first start: docker compose logs server1); POSTGRES_PASSWORD: set your own.
# More capacity: one replica a machine (or a core's worth of workers each, SOFTROOM_WORKERS),
# each with its /w/ routes in deploy/nginx/softroom.conf. A replica killed or stopped has its
# rooms taken over by the others within seconds, from their last checkpoints; clients resume.
# Only the proxy is published; db and redis are never on a port.

x-server: &server
  build: .
  # The supervisor of SOFTROOM_WORKERS workers on ports 8000.. (web.supervisor).
  command: ["softroom", "serve", "--host", "0.0.0.0", "--port", "8000"]
  user: "10001"
  volumes:
    # Uploaded bodies, by content hash: shared, so a room moved to another replica finds its
    # mesh (the replicas keep everything else in db).
    - softroom-bodies:/var/lib/softroom
  healthcheck:
    test: ["CMD", "python", "-c",
           "import urllib.request; [urllib.request.urlopen(f'http://127.0.0.1:{p}/api/health', timeout=2) for p in (8000, 8001)]"]
    interval: 10s
    timeout: 5s
    retries: 3
    start_period: 120s
  stop_signal: SIGINT
  stop_grace_period: 30s
  restart: unless-stopped

x-server-environment: &server-environment
  SOFTROOM_WORKERS: "2"
  SOFTROOM_PHYSICS_HZ: "1000"
  SOFTROOM_SEND_HZ: "30"
  SOFTROOM_DATA_DIR: /var/lib/softroom
  SOFTROOM_DATABASE_URL: postgresql+psycopg://softroom:${POSTGRES_PASSWORD:-softroom}@db/softroom
  SOFTROOM_REDIS_URL: redis://redis:6379/0
  SOFTROOM_ADMIN_TOKEN: ${SOFTROOM_ADMIN_TOKEN:-}
  SOFTROOM_PUBLIC_URL: https://${SOFTROOM_DOMAIN:-localhost}

services:
  proxy:
    image: nginx:1.27
    depends_on:
      server1:
        condition: service_healthy
      server2:
        condition: service_healthy
    ports:
      - "443:443"
      - "80:80"
    volumes:
      - ./deploy/nginx/softroom.conf:/etc/nginx/conf.d/default.conf:ro
      - ./deploy/certs:/etc/nginx/certs:ro
    healthcheck:
      test: ["CMD", "curl", "-fsk", "https://127.0.0.1/api/health"]
      interval: 10s
      timeout: 3s
      retries: 3
    restart: unless-stopped

  server1:
    <<: *server
    depends_on:
      db:
        condition: service_healthy
      redis:
        condition: service_healthy
    environment:
      <<: *server-environment
      SOFTROOM_WORKER_ID: server1
      SOFTROOM_WORKER_URL: https://${SOFTROOM_DOMAIN:-localhost}/w/1-{worker}
      SOFTROOM_INTERNAL_URL: http://server1:{port}

  server2:
    <<: *server
    depends_on:
      server1:  # after server1 migrated the database
        condition: service_healthy
    environment:
      <<: *server-environment
      SOFTROOM_WORKER_ID: server2
      SOFTROOM_WORKER_URL: https://${SOFTROOM_DOMAIN:-localhost}/w/2-{worker}
      SOFTROOM_INTERNAL_URL: http://server2:{port}

  db:
    image: postgres:16
    environment:
      POSTGRES_USER: softroom
      POSTGRES_DB: softroom
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-softroom}
    volumes:
      - softroom-db:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "softroom", "-d", "softroom"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

  redis:
    # Nothing in it needs keeping: leases and heartbeats are made again within seconds.
    image: redis:7
    command: ["redis-server", "--save", "", "--appendonly", "no"]
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

volumes:
  softroom-bodies:
  softroom-db:
