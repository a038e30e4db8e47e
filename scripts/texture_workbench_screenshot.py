"""Save a screenshot of the editor with the Texture dock (for the README's section for modders).

    xvfb-run -a -s "-screen 0 1920x1080x24" .venv/bin/python scripts/texture_workbench_screenshot.py FILE OUT.png [PATH]

Opens FILE in a 1400x860 main window with temporary settings, selects the
object at PATH (default: the first object with a texture under it), so the
Texture dock shows that texture at Fit zoom beside the 3D view, and grabs
the whole window.  Nothing is edited or saved.
"""
from __future__ import annotations

import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    source, out = Path(argv[0]), Path(argv[1])
    from PySide6.QtCore import Qt

    from editor_window import editor_window
    from threedmf.model.paths import parse_path
    from threedmf.model.scene.pixels import TEXTURE_TYPES

    with editor_window(source) as (app, window):
        doc = window.session.doc
        if len(argv) > 2:
            target = parse_path(argv[2])
        else:
            texture = next((p for p, n in doc.walk() if n.type_name in TEXTURE_TYPES), None)
            if texture is None:
                print(f"{source} has no texture", file=sys.stderr)
                return 1
            target = next((texture[:i] for i in range(1, len(texture) + 1)
                           if doc.node_at(texture[:i]).category == "geometry"), texture)
        dock = window.dock("textureWorkbench")
        window.resizeDocks([window.dock("propertyPanel") or window.docks()[1], dock], [330, 500], Qt.Orientation.Vertical)
        window.session.select([target])
        window.object_tree.reveal(target)
        dock.show()
        dock.raise_()
        for _ in range(30):
            app.processEvents()
        window.texture_workbench.set_zoom(None)
        window.scene_view.render_now()
        app.processEvents()
        window.screenshot().save(str(out))  # the GL view painted in (QWidget.grab reads it back black)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
