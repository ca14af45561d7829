# The softroom room server with its browser client (issue 5, 6). Build: docker build -t softroom .
# Stage 1: the client (Vite), which imports the JS codec from protocol/js/.
FROM node:20-slim AS client
WORKDIR /src
COPY protocol protocol
COPY client/package.json client/package-lock.json client/
RUN cd client && npm ci --no-audit --no-fund
COPY client client
RUN cd client && npm run build

# Stage 2: the Python server, serving client/dist at / and /dashboard/. Only the server's
# distribution: no tools, no scikit-fem, no matplotlib (docs/decisions/packaging.md). Its
# dependencies come from the hashed lock first, so the install resolves nothing.
FROM python:3.11-slim
WORKDIR /app
COPY requirements/server.lock requirements/
RUN pip install --no-cache-dir --require-hashes -r requirements/server.lock
COPY pyproject.toml README.md ./
COPY server server
COPY protocol protocol
RUN pip install --no-cache-dir --no-deps --no-build-isolation . && rm -rf server protocol build
COPY --from=client /src/client/dist /app/client-dist
# Not root: the server needs to write only its data directory (a volume in docker-compose.yml).
RUN useradd --system --uid 10001 --home-dir /var/lib/softroom --create-home softroom
USER softroom
ENV SOFTROOM_HOST=0.0.0.0 SOFTROOM_PORT=8000 SOFTROOM_CLIENT_DIST=/app/client-dist \
    SOFTROOM_DATA_DIR=/var/lib/softroom
VOLUME /var/lib/softroom
EXPOSE 8000
HEALTHCHECK --interval=10s --timeout=3s --start-period=120s \
    CMD python -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/health', timeout=2)"
CMD ["softroom", "serve", "--host", "0.0.0.0", "--port", "8000"]
