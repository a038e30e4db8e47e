"""Save a screenshot of the editor's Models dock on a bank of models (for the README's model-bank section).

    xvfb-run -a -s "-screen 0 1920x1080x24" .venv/bin/python scripts/models_dock_screenshot.py OUT.png [FILE [INDEX]]

Without FILE it writes a synthetic bank (one outer group of eight named,
coloured models, laid out as a game's ``*_Models`` file is) to a temporary
folder and opens that, so the picture carries no game's artwork.  It waits
for every thumbnail, isolates model INDEX (default 3) as a double-click in
the dock does, and grabs the whole 1400x860 window.  Nothing is saved.
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

SHAPES = [("Crate", "Box", (0.85, 0.55, 0.25)), ("Cone", "Cone", (0.9, 0.2, 0.2)),
          ("Pillar", "Cylinder", (0.3, 0.6, 0.95)), ("Boulder", "Ellipsoid", (0.6, 0.6, 0.55)),
          ("Ring", "Torus", (0.95, 0.8, 0.2)), ("Tower", "Cone", (0.4, 0.85, 0.4)),
          ("Barrel", "Cylinder", (0.6, 0.35, 0.2)), ("Egg", "Ellipsoid", (0.95, 0.95, 0.9))]


def synthetic_bank():
    """A Document laid out as a *_Models file: DisplayGroup of models, each named, coloured and moved apart."""
    from threedmf.io.import_build import name_element
    from threedmf.model import new
    from threedmf.model.document import Document

    bank = []
    for i, (name, kind, colour) in enumerate(SHAPES):
        bank.append(new("DisplayGroup", children=[name_element(name)], members=[
            new("Translate", translate=(2.5 * (i % 4), 0.0, -2.5 * (i // 4))),
            new(kind, children=[new("AttributeSet", children=[new("DiffuseColor", diffuseColor=colour)])])]))
    return Document(roots=[new("DisplayGroup", members=bank)])


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    out = Path(argv[0])
    from editor_window import editor_window
    from threedmf.io import write

    with tempfile.TemporaryDirectory() as tmp:
        source = Path(argv[1]) if len(argv) > 1 else Path(tmp) / "Synthetic_Models.3dmf"
        if len(argv) < 2:
            write(synthetic_bank(), source)
        index = int(argv[2]) if len(argv) > 2 else 3
        with editor_window(source) as (app, window):
            return _shoot(app, window, source, index, out)


def _shoot(app, window, source, index: int, out: Path) -> int:
    """Wait for the thumbnails, isolate model ``index`` as a double-click does, save the window."""
    from PySide6.QtCore import Qt

    window.scene_view.wait_build(30)
    dock = window.models_dock
    if not dock.models:
        print(f"{source} is not a bank of models", file=sys.stderr)
        return 1
    window.resizeDocks([window.dock("objectTree"), window.dock("modelsDock")], [300, 480], Qt.Orientation.Vertical)
    window.resizeDocks([window.dock("objectTree")], [430], Qt.Orientation.Horizontal)  # three columns of models
    deadline = time.monotonic() + 60
    while dock.pending() and time.monotonic() < deadline:
        app.processEvents()
    item = dock.list.item(min(index, dock.list.count() - 1))
    dock.list.setCurrentItem(item)
    dock._double_clicked(item)  # what a double-click does: select, isolate, frame
    window.object_tree.view.expandToDepth(0)
    for _ in range(30):
        app.processEvents()
    window.scene_view.render_now()
    app.processEvents()
    window.screenshot().save(str(out))  # the GL view painted in (QWidget.grab reads it back black)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
