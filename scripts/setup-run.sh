#!/usr/bin/env bash
# Install 3DMF Studio (same system packages and venv as scripts/setup-test.sh) and start the editor:
#
#   bash scripts/setup-run.sh [editor args, e.g. FILE.3dmf]
#
# With a display ($DISPLAY or $WAYLAND_DISPLAY set) this opens the editor: `3dmf edit FILE`, or on the
# bundled sample editor/samples/sample.3dmf when no file is given. Without one (e.g. over ssh) it says so
# in one line and runs `3dmf info` instead, on the files given or on the bundled sample.
set -euo pipefail

# shellcheck source=setup-test.sh
source "$(dirname "${BASH_SOURCE[0]}")/setup-test.sh" # functions only; sets REPO_ROOT and VENV

ensure_system_packages
ensure_venv
ensure_project "" # plain `pip install -e .`; an existing ".[test]" install counts

export QT_API=pyside6
CLI="$VENV/bin/3dmf"
SAMPLE="$REPO_ROOT/editor/samples/sample.3dmf"

if [ -n "${DISPLAY:-}" ] || [ -n "${WAYLAND_DISPLAY:-}" ]; then
    if "$CLI" edit --help >/dev/null 2>&1; then
        [ "$#" -gt 0 ] || set -- "$SAMPLE"
        exec "$CLI" edit "$@"
    fi
    echo "'3dmf edit' is not available in this installation: running '3dmf info' instead." >&2
else
    echo "No display available (DISPLAY is not set): running '3dmf info' instead of the editor." >&2
fi

if [ "$#" -eq 0 ]; then
    [ -f "$SAMPLE" ] || echo "note: the bundled sample $SAMPLE does not exist yet" >&2
    set -- "$SAMPLE"
fi
exec "$CLI" info "$@"
