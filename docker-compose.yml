# The same server as `softroom serve` (with its demo room), its rooms kept in a named volume so
# a restart (`restart: unless-stopped`) brings every room and link back (README: data).
# SOFTROOM_ADMIN_TOKEN: the operator's credential; unset, the server prints a new one at its
# first start (docker compose logs server). SOFTROOM_PUBLIC_URL: the address links carry.
services:
  server:
    build: .
    ports:
      - "8000:8000"
    environment:
      SOFTROOM_PHYSICS_HZ: "1000"
      SOFTROOM_SEND_HZ: "30"
      SOFTROOM_DATA_DIR: /var/lib/softroom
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
