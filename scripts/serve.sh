#!/usr/bin/env bash
# Quick start 1: install into the project's .venv and start API + dashboard + one worker
# with the embedded defaults (SQLite, SQL broker, ./var). Extra arguments go to api.serve
# (--port, --host, --workers N).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/venv.sh

ensure_venv
exec .venv/bin/python -m api.serve "$@"
