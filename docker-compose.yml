# Strider at scale: the API, N workers (docker compose up --scale worker=N), Redis, Postgres,
# and one artifact volume shared by the API (reads) and the workers (write).
x-strider-env: &strider-env
  STRIDER_DATABASE_URL: postgresql+psycopg://strider:strider@postgres:5432/strider
  STRIDER_BROKER_URL: redis://redis:6379/0
  STRIDER_DATA_DIR: /data
  STRIDER_ARTIFACT_DIR: /data/artifacts
  STRIDER_API_TOKEN: ${STRIDER_API_TOKEN:-}
  STRIDER_MAX_TABLE_BYTES: ${STRIDER_MAX_TABLE_BYTES:-4294967296}

services:
  api:
    build: .
    command: ["python", "-m", "api.serve", "--workers", "0", "--host", "0.0.0.0", "--port", "8000"]
    restart: unless-stopped
    environment: *strider-env
    ports:
      - "${STRIDER_PORT:-8000}:8000"
    volumes:
      - artifacts:/data
    depends_on:
      postgres:
        condition: service_healthy
      redis:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/v1/health')"]
      interval: 10s
      timeout: 5s
      retries: 5

  worker:
    build: .
    command: ["python", "-m", "workers"]
    restart: unless-stopped          # a worker killed for memory comes back
    environment: *strider-env
    volumes:
      - artifacts:/data
    depends_on:
      api:
        condition: service_healthy
    stop_grace_period: 30s
    deploy:
      replicas: ${STRIDER_WORKERS:-2}

  redis:
    image: redis:7-alpine
    command: ["redis-server", "--appendonly", "yes"]
    volumes:
      - redis:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 10

  postgres:
    image: postgres:16-alpine
    environment:
      POSTGRES_USER: strider
      POSTGRES_PASSWORD: strider
      POSTGRES_DB: strider
    volumes:
      - postgres:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U strider -d strider"]
      interval: 5s
      timeout: 3s
      retries: 10

volumes:
  artifacts:
  postgres:
  redis:
