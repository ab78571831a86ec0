#!/usr/bin/env bash
# Quick start 2: install what the tests need and run the whole suite; pytest's exit code is ours.
set -euo pipefail
cd "$(dirname "$0")/.."

if [ ! -x .venv/bin/python ]; then
    python3.11 -m venv .venv 2>/dev/null || python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -e ".[test]"
if [ -f sdk/pyproject.toml ]; then
    .venv/bin/python -m pip install --quiet -e ./sdk
fi

apt_updated=""
apt_install() {
    if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
        echo "test.sh: cannot install $* (need root and apt-get); dependent tests will skip or fail" >&2
        return 0
    fi
    if [ -z "$apt_updated" ]; then
        apt-get update -qq && apt_updated=1
    fi
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@"
}

# The browser tests drive Debian's chromium through Playwright.
[ -x /usr/bin/chromium ] || apt_install chromium
# The compose test needs a compose front-end wherever the docker CLI exists.
if command -v docker >/dev/null && ! docker compose version >/dev/null 2>&1 \
        && ! command -v docker-compose >/dev/null; then
    apt_install docker-compose
fi

exec .venv/bin/python -m pytest -q "$@"
