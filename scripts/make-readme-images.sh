#!/usr/bin/env bash
# Regenerate the images shown in README.md with `3dmf render` (headless; no X server needed).
# Usage: bash scripts/make-readme-images.sh   (after scripts/setup-run.sh or setup-test.sh)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
CLI="${VENV:-.venv}/bin/3dmf"
CORPUS="${THREEDMF_CORPUS:-../shared/corpus}"
"$CLI" render editor/samples/sample.3dmf -o docs/images/sample.png --size 640x480 --aa
# Quesa's logo scene (BSD-licensed sample from the Quesa SDK), when the corpus is at hand
if [ -f "$CORPUS/jwwalker_Quesa__quesa.3dmf" ]; then
    "$CLI" render "$CORPUS/jwwalker_Quesa__quesa.3dmf" -o docs/images/quesa-logo.png --size 320x320 --aa
fi
# The same scene exported to GLB and imported back (README: interchange), both from the iso view
if [ -f "$CORPUS/jwwalker_Quesa__quesa.3dmf" ]; then
    TMP="$(mktemp -d)"
    "$CLI" render "$CORPUS/jwwalker_Quesa__quesa.3dmf" -o docs/images/quesa-iso.png --size 320x320 --aa --view iso
    "$CLI" export "$CORPUS/jwwalker_Quesa__quesa.3dmf" -o "$TMP/quesa.glb"
    "$CLI" import "$TMP/quesa.glb" -o "$TMP/quesa-back.3dmf"
    "$CLI" render "$TMP/quesa-back.3dmf" -o docs/images/quesa-glb-roundtrip.png --size 320x320 --aa --view iso
    rm -rf "$TMP"
fi
# The editor window on the same scene (needs an X display: a virtual one when xvfb-run is installed)
if [ -f "$CORPUS/jwwalker_Quesa__quesa.3dmf" ]; then
    RUN=()
    if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null; then
        RUN=(xvfb-run -a -s "-screen 0 1920x1080x24 -nolisten tcp")
    fi
    "${RUN[@]}" "${VENV:-.venv}/bin/python" scripts/editor_screenshot.py "$CORPUS/jwwalker_Quesa__quesa.3dmf" docs/images/editor.png
fi
# The Texture dock on a textured Quesa test model (BSD header; README: for modders)
if [ -f "$CORPUS/jwwalker_Quesa__texture-interference.3dmf" ]; then
    RUN=()
    if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null; then
        RUN=(xvfb-run -a -s "-screen 0 1920x1080x24 -nolisten tcp")
    fi
    "${RUN[@]}" "${VENV:-.venv}/bin/python" scripts/texture_workbench_screenshot.py "$CORPUS/jwwalker_Quesa__texture-interference.3dmf" docs/images/texture-workbench.png
fi
# The Models dock on a synthetic bank of models laid out as a game's *_Models file (no game artwork; README: model banks)
RUN=()
if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null; then
    RUN=(xvfb-run -a -s "-screen 0 1920x1080x24 -nolisten tcp")
fi
"${RUN[@]}" "${VENV:-.venv}/bin/python" scripts/models_dock_screenshot.py docs/images/models-dock.png
