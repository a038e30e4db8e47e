"""Save a screenshot of the editor window on a scene (for the README).

    xvfb-run -a -s "-screen 0 1920x1080x24" .venv/bin/python scripts/editor_screenshot.py FILE OUT.png [PATH] [MODE]

Opens FILE in a 1400x860 main window with temporary settings, selects the
object at PATH (default: the first geometry) so the tree, the 3D view and the
property panel all show it, shows the transform handles of MODE (select, move, rotate,
scale; default move), and grabs the whole window.
"""
from __future__ import annotations

import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    source, out = Path(argv[0]), Path(argv[1])
    mode = argv[3] if len(argv) > 3 else "move"
    from editor_window import editor_window
    from threedmf.model.paths import parse_path

    with editor_window(source) as (app, window):
        doc = window.session.doc
        if len(argv) > 2:
            target = parse_path(argv[2])
        else:
            target = next((p for p, n in doc.walk() if n.category == "geometry"), ("0",))
        window.session.select([target])
        window.object_tree.reveal(target)
        for _ in range(30):
            app.processEvents()
        if mode != "select":  # show the transform handles of that mode on the selection
            window.scene_view.handles.set_mode(mode)
            for _ in range(30):
                app.processEvents()
        window.scene_view.render_now()
        app.processEvents()
        window.screenshot().save(str(out))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
