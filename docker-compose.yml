# The same server as `softroom serve` (with its demo room), its rooms kept in a named volume so
# a restart (`restart: unless-stopped`) brings every room and link back (README: data).
# SOFTROOM_ADMIN_TOKEN: the operator's credential; unset, the server prints a new one at its
# first start (docker compose logs server). SOFTROOM_PUBLIC_URL: the address links carry.
# The rooms, accounts and checkpoints live in PostgreSQL (`db`, never published on a port);
# uploaded bodies stay in the server's volume. POSTGRES_PASSWORD: set your own.
# Which server owns which room, and the servers' heartbeats, live in Redis (`redis`, never
# published on a port; docs/decisions/room-directory.md): nothing there needs keeping.
services:
  redis:
    image: redis:7
    command: ["redis-server", "--save", "", "--appendonly", "no"]
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped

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

  server:
    build: .
    depends_on:
      db:
        condition: service_healthy
      redis:
        condition: service_healthy
    ports:
      - "8000:8000"
    environment:
      SOFTROOM_PHYSICS_HZ: "1000"
      SOFTROOM_SEND_HZ: "30"
      SOFTROOM_DATA_DIR: /var/lib/softroom
      SOFTROOM_DATABASE_URL: postgresql+psycopg://softroom:${POSTGRES_PASSWORD:-softroom}@db/softroom
      SOFTROOM_REDIS_URL: redis://redis:6379/0
      SOFTROOM_ADMIN_TOKEN: ${SOFTROOM_ADMIN_TOKEN:-}
      SOFTROOM_PUBLIC_URL: ${SOFTROOM_PUBLIC_URL:-http://localhost:8000}
    volumes:
      - softroom-data:/var/lib/softroom
    user: "10001"
    healthcheck:
      test: ["CMD", "python", "-c",
             "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/health', timeout=2)"]
      interval: 10s
      timeout: 3s
      retries: 3
      start_period: 120s
    stop_signal: SIGINT
    stop_grace_period: 30s
    restart: unless-stopped

volumes:
  softroom-data:
  softroom-db:
