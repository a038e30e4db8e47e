"""Widgets use the session only through SessionAPI, and never import the editor."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

pytest.importorskip("PySide6")

WIDGETS = Path(__file__).resolve().parents[2] / "widgets"


def _protocol_members() -> set[str]:
    from threedmf.widgets.session_api import SessionAPI

    names = set(SessionAPI.__annotations__)
    names |= {n for n, v in vars(SessionAPI).items() if callable(v) and not n.startswith("_")}
    return names


def test_widgets_touch_only_what_the_protocol_lists():
    members = _protocol_members()
    used: dict[str, set[str]] = {}
    for source in WIDGETS.glob("*.py"):
        for name in re.findall(r"\bsession\.([A-Za-z_]\w*)", source.read_text()):
            used.setdefault(name, set()).add(source.name)
    assert used, "the scan found no session use at all"
    unknown = {name: files for name, files in used.items() if name not in members}
    assert not unknown, f"widgets use session members SessionAPI does not list: {unknown}"


def test_widgets_never_import_the_editor():
    offenders = [p.name for p in WIDGETS.glob("*.py")
                 if re.search(r"^\s*(from|import)\s+(threedmf\.editor|\.\.editor)", p.read_text(), re.M)]
    assert offenders == []


@pytest.mark.gui
def test_the_editor_session_provides_the_protocol(qapp):
    from threedmf.editor.session import Session
    from threedmf.widgets.session_api import SessionAPI

    session = Session()
    assert isinstance(session, SessionAPI)
    for name in _protocol_members():
        assert hasattr(session, name), name
