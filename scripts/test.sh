#!/usr/bin/env bash
# Quick start 2: install what the tests need and run the whole suite; pytest's exit code is ours.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/venv.sh

ensure_venv test

# The browser tests drive Debian's chromium through Playwright.
[ -x /usr/bin/chromium ] || apt_install chromium || true
# The compose test needs a compose front-end wherever the docker CLI exists.
if command -v docker >/dev/null && ! docker compose version >/dev/null 2>&1 \
        && ! command -v docker-compose >/dev/null; then
    apt_install docker-compose || true
fi

exec .venv/bin/python -m pytest -q "$@"
