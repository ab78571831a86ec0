# One image for the API and the workers; the command picks the role (see docker-compose.yml).
FROM python:3.11-slim-bookworm

ENV PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 \
    NUMBA_CACHE_DIR=/var/cache/numba \
    STRIDER_DATA_DIR=/data STRIDER_HOST=0.0.0.0 STRIDER_PORT=8000
RUN apt-get update && apt-get install -y --no-install-recommends git && rm -rf /var/lib/apt/lists/*
WORKDIR /app
COPY pyproject.toml ./
COPY core ./core
COPY storage ./storage
COPY api ./api
COPY workers ./workers
COPY migrations ./migrations
COPY frontend ./frontend
RUN pip install -e . && useradd --create-home strider \
    && mkdir -p /data /var/cache/numba && chown strider /data /var/cache/numba
USER strider
EXPOSE 8000
CMD ["python", "-m", "api.serve", "--workers", "0"]
