#!/usr/bin/env bash
# Install everything 3DMF Studio needs and run the whole test suite headless.
#
#   bash scripts/setup-test.sh [pytest args...]      e.g.  bash scripts/setup-test.sh -q -k parser
#
# Idempotent, for a fresh Debian 12 / Ubuntu machine (root, or a user with sudo):
#   1. installs the Debian packages Qt + VTK need under Xvfb (apt only when one is missing);
#   2. creates a venv at ${VENV:-.venv} (repo root) and `pip install -e ".[test]"`; the install is
#      skipped when a stamp inside the venv says pyproject.toml has not changed since;
#   3. runs `python -m pytest "$@"` under xvfb-run with Qt on xcb and Mesa software rendering.
# Exits with pytest's status; exit 5 (no test collected) is reported and is a failure.
#
# Environment: VENV (venv path, relative to the repo root unless absolute), PYTHON (interpreter used to
# create the venv, default python3), THREEDMF_CORPUS (see tests/conftest.py).
#
# scripts/setup-run.sh sources this file for its functions: nothing runs unless it is executed.
set -euo pipefail

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="${VENV:-.venv}"
case "$VENV" in /*) ;; *) VENV="$REPO_ROOT/$VENV" ;; esac
PYTHON="${PYTHON:-python3}"

# Debian packages for PySide6 (xcb platform plugin) + VTK (Mesa llvmpipe) under Xvfb; see
# ../shared/ci-recipe.md. QT_DEBUG_PLUGINS=1 names the real missing library when Qt complains.
APT_PACKAGES=(
    xvfb xauth libgl1 libegl1 libgl1-mesa-dri libglx-mesa0 libegl-mesa0
    libglib2.0-0 libdbus-1-3 libfontconfig1 libfreetype6 fonts-dejavu-core libxkbcommon0
    libxkbcommon-x11-0 libxcb-cursor0 libxcb-icccm4 libxcb-image0 libxcb-keysyms1
    libxcb-render-util0 libxcb-shape0
)

log() { printf '[setup] %s\n' "$*" >&2; }
die() { printf '[setup] ERROR: %s\n' "$*" >&2; exit 1; }

as_root() {
    if [ "$(id -u)" -eq 0 ]; then
        "$@"
    elif command -v sudo >/dev/null 2>&1; then
        sudo "$@"
    else
        die "need root (or sudo) to run: $*"
    fi
}

# True when the Debian package (or its Ubuntu 24.04 "t64" rename, e.g. libglib2.0-0t64) is installed.
deb_installed() {
    local p status
    for p in "$1" "${1}t64"; do
        status="$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)"
        [[ "$status" == *" installed" ]] && return 0
    done
    return 1
}

apt_install() {
    command -v apt-get >/dev/null 2>&1 || die "apt-get not found; install these packages by hand: $*"
    log "apt-get install $*"
    local aptlog
    aptlog="$(mktemp)"
    if ! { as_root env DEBIAN_FRONTEND=noninteractive apt-get update -q &&
        as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "$@"; } \
        </dev/null >"$aptlog" 2>&1; then
        tail -n 40 "$aptlog" >&2
        rm -f "$aptlog"
        die "apt-get failed"
    fi
    rm -f "$aptlog"
}

ensure_system_packages() {
    local missing=() p
    command -v "$PYTHON" >/dev/null 2>&1 || missing+=(python3)
    if command -v dpkg-query >/dev/null 2>&1; then
        for p in "${APT_PACKAGES[@]}"; do
            deb_installed "$p" || missing+=("$p")
        done
    else
        log "not a Debian-like system (no dpkg): assuming the system libraries are present"
    fi
    if [ "${#missing[@]}" -gt 0 ]; then
        apt_install "${missing[@]}"
    fi
}

# Create the venv; a directory without a working interpreter is rebuilt.
ensure_venv() {
    if [ -x "$VENV/bin/python" ] && "$VENV/bin/python" -c 'import sys' >/dev/null 2>&1; then
        return 0
    fi
    if ! "$PYTHON" -c 'import venv, ensurepip' >/dev/null 2>&1; then
        # Debian splits venv/ensurepip off into python3-venv (python3.X-venv).
        apt_install python3-venv
    fi
    log "creating venv $VENV"
    "$PYTHON" -m venv --clear "$VENV"
    printf '*\n' >"$VENV/.gitignore" # keep the venv out of `git status`
}

# Fingerprint of what an install depends on: pyproject.toml and the venv's interpreter.
install_fingerprint() {
    { cat "$REPO_ROOT/pyproject.toml"; "$VENV/bin/python" -c 'import sys; print(sys.version)'; } |
        sha256sum | cut -d' ' -f1
}

# True when the venv holds an up-to-date install with the given extras, or a superset ("test" covers "").
project_installed() {
    local extras="${1:-}" fp s
    "$VENV/bin/python" -c 'import importlib.metadata as m; m.version("threedmf-studio")' >/dev/null 2>&1 ||
        return 1
    fp="$(install_fingerprint)"
    for s in "$VENV/.threedmf-install-${extras:-base}" "$VENV/.threedmf-install-test"; do
        if [ -f "$s" ] && [ "$(cat "$s")" = "$fp" ]; then return 0; fi
    done
    return 1
}

# `pip install -e ".[EXTRAS]"` unless a stamp in the venv shows the same install is already done.
# Usage: ensure_project [EXTRAS] (e.g. "test"; "" for the plain package).
ensure_project() {
    local extras="${1:-}" spec="."
    [ -n "$extras" ] && spec=".[$extras]"
    project_installed "$extras" && return 0
    log "pip install -e \"$spec\" (first run or pyproject.toml changed; takes a while)"
    (cd "$REPO_ROOT" && "$VENV/bin/python" -m pip install -qq --upgrade pip &&
        "$VENV/bin/python" -m pip install -qq -e "$spec")
    rm -f "$VENV"/.threedmf-install-*
    install_fingerprint >"$VENV/.threedmf-install-${extras:-base}"
}

# The Khronos glTF validator (npm package gltf-validator) for the glTF export tests, under $VENV/node;
# tests/gltf_validator.py finds it there. Node.js comes from apt only when `node` is missing. Offline or
# without npm this logs why and carries on: the validator tests then skip with that reason.
GLTF_VALIDATOR_VERSION="2.0.0-dev.3.10"
ensure_gltf_validator() {
    local prefix="$VENV/node" pkg="$VENV/node/node_modules/gltf-validator/package.json"
    export GLTF_VALIDATOR_DIR="$prefix/node_modules/gltf-validator" # where tests/gltf_validator.py looks
    if [ -f "$pkg" ] && grep -q "\"version\": *\"$GLTF_VALIDATOR_VERSION\"" "$pkg"; then
        return 0
    fi
    if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
        if command -v apt-get >/dev/null 2>&1; then
            (apt_install nodejs npm) || log "apt-get could not install nodejs npm"
        fi
    fi
    if ! command -v npm >/dev/null 2>&1; then
        log "npm not available: the glTF validator tests will be skipped"
        return 0
    fi
    log "npm install gltf-validator@$GLTF_VALIDATOR_VERSION (into $prefix)"
    mkdir -p "$prefix"
    if ! npm install --prefix "$prefix" --no-audit --no-fund --silent --no-save \
        "gltf-validator@$GLTF_VALIDATOR_VERSION" </dev/null >/dev/null 2>&1; then
        log "npm install gltf-validator failed (offline?): the glTF validator tests will be skipped"
    fi
    return 0
}

run_tests() {
    cd "$REPO_ROOT"
    export QT_API=pyside6 QT_QPA_PLATFORM=xcb LIBGL_ALWAYS_SOFTWARE=1
    unset WAYLAND_DISPLAY
    local rc=0
    xvfb-run -a -s "-screen 0 1920x1080x24 -nolisten tcp" \
        "$VENV/bin/python" -m pytest "$@" || rc=$?
    if [ "$rc" -eq 5 ]; then
        log "FAILED: pytest collected no test (exit 5)"
    elif [ "$rc" -ne 0 ]; then
        log "pytest exited with status $rc"
    fi
    return "$rc"
}

main() {
    ensure_system_packages
    ensure_venv
    ensure_project test
    ensure_gltf_validator
    run_tests "$@"
}

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
    main "$@"
fi
