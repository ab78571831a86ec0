#!/usr/bin/env bash
# Quick start 1: install into the project's .venv and start API + dashboard + one worker
# with the embedded defaults (SQLite, SQL broker, ./var). Extra arguments go to api.serve
# (--port, --host, --workers N).
set -euo pipefail
cd "$(dirname "$0")/.."

if [ ! -x .venv/bin/python ]; then
    python3.11 -m venv .venv 2>/dev/null || python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -e .
if [ -f sdk/pyproject.toml ]; then
    .venv/bin/python -m pip install --quiet -e ./sdk
fi
exec .venv/bin/python -m api.serve "$@"
