"""A Python console inside the editor, for inspecting and scripting the open document.

Bound names: ``doc`` (always the *current* document: rebound when another
is opened), ``selection``, ``session``, ``window``, ``push`` (do a model
command with undo), and the ``threedmf.model`` package as ``model``.  Edits
made directly on ``doc`` bypass undo and the views; ``push(command)`` is the
way to change the document so that both follow.
"""
from __future__ import annotations

import code
import contextlib
import io
import sys
import traceback

from PySide6.QtCore import Qt
from PySide6.QtGui import QFont, QFontDatabase
from PySide6.QtWidgets import QLineEdit, QPlainTextEdit, QVBoxLayout, QWidget


class _Interpreter(code.InteractiveConsole):
    """Tracebacks go to the console's output, never to an application-wide excepthook."""

    def showtraceback(self) -> None:
        kind, value, tb = sys.exc_info()
        self.write("".join(traceback.format_exception(kind, value, tb.tb_next if tb else None)))

    def showsyntaxerror(self, filename=None, **kwargs) -> None:
        kind, value, _ = sys.exc_info()
        self.write("".join(traceback.format_exception_only(kind, value)))


class _Input(QLineEdit):
    """One input line with Up/Down history."""

    def __init__(self, console: Console):
        super().__init__()
        self.console = console
        self.history: list[str] = []
        self.position = 0

    def keyPressEvent(self, event) -> None:
        if event.key() in (Qt.Key.Key_Up, Qt.Key.Key_Down) and self.history:
            step = -1 if event.key() == Qt.Key.Key_Up else 1
            self.position = max(0, min(len(self.history), self.position + step))
            self.setText(self.history[self.position] if self.position < len(self.history) else "")
            return
        super().keyPressEvent(event)


class Console(QWidget):
    def __init__(self, session, window=None, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("console")
        self.session = session
        from threedmf import model

        self.namespace: dict = {"__name__": "__console__", "session": session, "window": window,
                                "selection": session.selection, "push": session.push, "model": model}
        view = getattr(window, "scene_view", None)
        if view is not None:  # picking from scripts: pick(x, y, pick_id=None), pick_ray(origin, direction, pick_id=None)
            self.namespace.update(pick=view.pick, pick_ray=view.pick_ray)
        if hasattr(window, "move_selection"):  # world-space edits of the selection, one undo step each (issue 12)
            self.namespace.update(move_selection=window.move_selection, rotate_selection=window.rotate_selection,
                                  scale_selection=window.scale_selection)
        self._bind()
        session.replaced.connect(self._bind)
        self.interpreter = _Interpreter(self.namespace)
        self.output = QPlainTextEdit(readOnly=True)
        self.output.setObjectName("consoleOutput")
        mono = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
        self.output.setFont(mono if isinstance(mono, QFont) else QFont("monospace"))
        self.input = _Input(self)
        self.input.setObjectName("consoleInput")
        self.input.setFont(self.output.font())
        self.input.setPlaceholderText(">>> Python: doc, selection, session, window, push(command)")
        self.input.returnPressed.connect(self._enter)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.output)
        layout.addWidget(self.input)
        self._more = False

    def _bind(self) -> None:
        self.namespace["doc"] = self.session.doc

    def _enter(self) -> None:
        line = self.input.text()
        self.input.clear()
        if line.strip():
            self.input.history.append(line)
        self.input.position = len(self.input.history)
        self.execute(line)

    def execute(self, source: str) -> str:
        """Run one line (or a complete multi-line block) as if typed; returns and shows what it printed."""
        buffer = io.StringIO()
        shown = []
        with contextlib.redirect_stdout(buffer), contextlib.redirect_stderr(buffer):
            for line in source.splitlines() or [""]:
                shown.append(("... " if self._more else ">>> ") + line)
                self._more = self.interpreter.push(line)
        text = buffer.getvalue()
        self.output.appendPlainText("\n".join(shown) + ("\n" + text.rstrip("\n") if text.strip() else ""))
        return text
