# Sourced by serve.sh and test.sh: the project's virtual environment and Debian packages.

apt_updated=""
apt_install() {
    if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
        echo "$0: cannot install $* (needs root and apt-get)" >&2
        return 1
    fi
    if [ -z "$apt_updated" ]; then
        apt-get update -qq && apt_updated=1
    fi
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@"
}

# Create .venv with Python 3.11 if missing, then install the service (with extras "$1") and the SDK.
ensure_venv() {
    local extras="${1:-}"
    if [ ! -x .venv/bin/python ]; then
        local py
        py="$(command -v python3.11 || command -v python3)"
        # A fresh Debian ships python3 without ensurepip; python3-venv provides it.
        "$py" -m venv .venv 2>/dev/null || { rm -rf .venv; apt_install python3-venv && "$py" -m venv .venv; }
    fi
    # Installs are editable, so only a change of the pinned requirements needs pip again;
    # skipping it also lets the service start without a network once installed.
    local stamp=".venv/.strider-installed" want
    want="$(cat pyproject.toml sdk/pyproject.toml 2>/dev/null | sha256sum | cut -d' ' -f1) ${extras}"
    if [ -f "$stamp" ] && grep -qxF -- "$want" "$stamp"; then
        return 0
    fi
    .venv/bin/python -m pip install --quiet --upgrade pip
    .venv/bin/python -m pip install --quiet -e ".${extras:+[$extras]}"
    if [ -f sdk/pyproject.toml ]; then
        .venv/bin/python -m pip install --quiet -e ./sdk
    fi
    echo "$want" >> "$stamp"
}
