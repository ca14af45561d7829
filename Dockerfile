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
ENV SOFTROOM_HOST=0.0.0.0 SOFTROOM_PORT=8000 SOFTROOM_CLIENT_DIST=/app/client-dist
EXPOSE 8000
CMD ["softroom", "serve", "--host", "0.0.0.0", "--port", "8000"]
