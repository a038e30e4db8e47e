"""Non-modal notices across the top of the window: a sentence and a few buttons (as Qt Creator and VS Code do).

"The file changed on disk" and "this file is also open in another window"
must not block the user the way a modal box does, nor vanish the way a
status-bar message does after a few seconds.  An :class:`InfoArea` is a
fixed tool bar under the menu that holds one :class:`InfoBar` per kind of
notice (a newer notice of a kind replaces the older one) and hides itself
when it is empty.  Every bar and button has an objectName, so tests find and
click them like a user.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence

from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import QPalette
from PySide6.QtWidgets import QFrame, QHBoxLayout, QLabel, QPushButton, QToolBar, QToolButton, QVBoxLayout, QWidget

#: (objectName, label, what the button does); the bar closes after the action unless it returns False.
Button = tuple[str, str, Callable[[], object]]


class InfoBar(QFrame):
    """One notice: text, buttons, and a close cross."""

    closed = Signal(object)  # this bar

    def __init__(self, kind: str, text: str, buttons: Sequence[Button] = (), parent: QWidget | None = None):
        super().__init__(parent)
        self.kind = kind
        self._dismissed = False
        self.setObjectName(f"{kind}Bar")
        self.setFrameShape(QFrame.Shape.StyledPanel)
        self.setAutoFillBackground(True)
        palette = self.palette()
        palette.setColor(QPalette.ColorRole.Window, palette.color(QPalette.ColorRole.ToolTipBase))
        palette.setColor(QPalette.ColorRole.WindowText, palette.color(QPalette.ColorRole.ToolTipText))
        self.setPalette(palette)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(8, 3, 3, 3)
        self.label = QLabel(text)
        self.label.setObjectName("infoBarText")
        self.label.setWordWrap(True)
        self.label.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        layout.addWidget(self.label, 1)
        self.buttons: dict[str, QPushButton] = {}
        for name, label, action in buttons:
            button = QPushButton(label)
            button.setObjectName(name)
            button.clicked.connect(lambda _=False, act=action: self._run(act))
            layout.addWidget(button)
            self.buttons[name] = button
        close = QToolButton()
        close.setObjectName("infoBarClose")
        close.setText("✕")
        close.setToolTip("Dismiss")
        close.setAutoRaise(True)
        close.clicked.connect(self.dismiss)
        layout.addWidget(close)

    @property
    def text(self) -> str:
        return self.label.text()

    def _run(self, action: Callable[[], object]) -> None:
        if action() is not False:
            self.dismiss()

    def dismiss(self) -> None:
        if self._dismissed:
            return
        self._dismissed = True
        self.hide()
        self.closed.emit(self)
        self.deleteLater()


class InfoArea(QToolBar):
    """The strip of notices under the menu bar; hidden while there are none."""

    def __init__(self, parent: QWidget | None = None):
        super().__init__("Notices", parent)
        self.setObjectName("infoArea")
        self.setMovable(False)
        self.setFloatable(False)
        self.toggleViewAction().setVisible(False)  # not a tool bar the user turns on or off
        self._box = QWidget()
        self._layout = QVBoxLayout(self._box)
        self._layout.setContentsMargins(0, 0, 0, 0)
        self._layout.setSpacing(2)
        self.addWidget(self._box)
        self._bars: dict[str, InfoBar] = {}
        self.setVisible(False)

    def show_bar(self, kind: str, text: str, buttons: Sequence[Button] = ()) -> InfoBar:
        """Show a notice of this kind (replacing an earlier one of the same kind)."""
        self.close_bar(kind)
        bar = InfoBar(kind, text, buttons, self._box)
        bar.closed.connect(self._forget)
        self._layout.addWidget(bar)
        self._bars[kind] = bar
        self.setVisible(True)
        return bar

    def bar(self, kind: str) -> InfoBar | None:
        return self._bars.get(kind)

    def bars(self) -> list[InfoBar]:
        return list(self._bars.values())

    def close_bar(self, kind: str) -> None:
        bar = self._bars.get(kind)
        if bar is not None:
            bar.dismiss()

    def _forget(self, bar: InfoBar) -> None:
        if self._bars.get(bar.kind) is bar:  # not a newer bar of the same kind shown by this bar's own button
            del self._bars[bar.kind]
        self._layout.removeWidget(bar)
        self.setVisible(bool(self._bars))
