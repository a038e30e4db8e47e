"""Reading a file off the UI thread, with progress and cancel.

The job (a :class:`~threedmf.widgets.background.Task`, the helper the scene
build and the pick-index warm-up use too) reads the bytes itself in chunks
(progress by file size), then parses them; the reader reports how far it has
got every few hundred objects (progress by position in the file) and stops
when the load is cancelled, so *cancel* releases the window at once and the
worker ends soon after: the current document stays.  An injected reader
(tests) that takes no progress argument is run silently, its result dropped
if cancelled meanwhile.
"""
from __future__ import annotations

import os
import time
from collections.abc import Callable

from PySide6.QtCore import QObject, QTimer, Signal
from PySide6.QtWidgets import QHBoxLayout, QLabel, QProgressBar, QPushButton, QWidget
from threedmf.io import ReadCancelled
from threedmf.model.document import Document
from threedmf.model.findings import ThreeDMFError
from threedmf.widgets.background import Control, Task

CHUNK = 4 << 20

Reader = Callable[[bytes, str], Document]


def _default_reader(data: bytes, name: str, progress=None) -> Document:
    from threedmf.io import read_bytes

    return read_bytes(data, name, progress, freeze_gc=True)  # the editor owns the interpreter: keep gc off the tree


PARSE_REPORT_S = 0.1  # at most ten parse progress reports a second reach the UI thread


def load_job(path: str, reader: Reader) -> Callable[[Control], Document]:
    """The work of one load, for a background Task: reports ("read", done, size) then ("parse", done, total)."""

    def job(control: Control) -> Document:
        data = _read_bytes(path, control)
        control.report(("read", 0, 0))  # all bytes in: the parse begins (busy until it reports)
        doc = _parse(data, path, reader, control)
        doc.path = path
        return doc

    return job


def _parse(data: bytes, path: str, reader: Reader, control: Control) -> Document:
    if reader is not _default_reader:
        return reader(data, path)
    last = [0.0]

    def progress(done: int, total: int) -> None:
        if control.cancelled:
            raise ReadCancelled()
        now = time.monotonic()
        if now - last[0] >= PARSE_REPORT_S:
            last[0] = now
            control.report(("parse", done, total))

    return reader(data, path, progress)


def _read_bytes(path: str, control: Control) -> bytes:
    from threedmf.io.files import open_input

    try:
        try:
            fh = open_input(path)  # folders, devices, FIFOs and files not starting as 3DMF are refused at once
        except ThreeDMFError as exc:
            prefix = f"{path}: "
            raise ThreeDMFError(exc.message[len(prefix):] if exc.message.startswith(prefix) else exc.message,
                                exc.location) from None
        parts: list[bytes] = []
        done = 0
        with fh:
            size = os.fstat(fh.fileno()).st_size
            while True:
                control.check()
                chunk = fh.read(CHUNK)
                if not chunk:
                    return b"".join(parts)
                parts.append(chunk)
                done += len(chunk)
                control.report(("read", done, size))
    except IsADirectoryError:
        raise ThreeDMFError("is a folder, not a file") from None
    except FileNotFoundError:
        raise ThreeDMFError("no such file") from None
    except PermissionError:
        raise ThreeDMFError("permission denied") from None
    except OSError as exc:
        raise ThreeDMFError(f"cannot read ({exc.strerror or exc})") from None


def _message(exc: BaseException) -> str:
    if isinstance(exc, ThreeDMFError):
        where = str(exc.location)
        return f"{where}: {exc.message}" if where else exc.message
    # a defect must still reach the user as a message, not a traceback
    return f"internal error while reading ({type(exc).__name__}: {exc})"


class Loader(QObject):
    """Loads one file at a time in the background; ``reader`` is injectable (tests slow it down)."""

    started = Signal(str)  # path
    progress = Signal(int, int, float)  # bytes read, total (0 = parsing), seconds elapsed
    parse_progress = Signal(int, int, float)  # position the parser reached, total, seconds elapsed
    finished = Signal(object)  # Document, only if not cancelled
    failed = Signal(str, str)  # path, message (with location)
    cancelled = Signal(str)  # path
    idle = Signal()  # after finished, failed or cancelled: the window is usable again

    def __init__(self, parent: QObject | None = None, reader: Reader | None = None):
        super().__init__(parent)
        self.reader: Reader = reader or _default_reader
        self._current: Task | None = None
        self._path = ""
        self._running: set[Task] = set()  # includes cancelled loads still parsing
        self._t0 = 0.0

    @property
    def busy(self) -> bool:
        return self._current is not None

    @property
    def threads_running(self) -> int:
        return len(self._running)

    def load(self, path: str) -> None:
        """Start reading ``path``; an earlier load still in progress is cancelled."""
        if self._current is not None:
            self.cancel()
        path = str(path)
        task = Task(load_job(path, self.reader), name=f"load {os.path.basename(path)}")
        self._current, self._path = task, path
        self._running.add(task)
        self._t0 = time.monotonic()
        task.progress.connect(self._on_progress)
        task.succeeded.connect(self._on_loaded)
        task.failed.connect(self._on_failed)
        task.ended.connect(lambda t=task: self._running.discard(t))
        self.started.emit(path)
        task.start()

    def cancel(self) -> None:
        task = self._current
        if task is None:
            return
        task.cancel()
        self._current = None
        self.cancelled.emit(self._path)
        self.idle.emit()

    def wait(self, ms: int = 30000) -> bool:
        """Block until every load (cancelled ones too) has stopped: before the application quits."""
        return all(t.wait(ms) for t in list(self._running))

    def _on_progress(self, report: tuple) -> None:
        kind, done, total = report
        elapsed = time.monotonic() - self._t0
        (self.progress if kind == "read" else self.parse_progress).emit(done, total, elapsed)

    def _on_loaded(self, doc: Document) -> None:
        self._current = None
        self.finished.emit(doc)
        self.idle.emit()

    def _on_failed(self, exc: BaseException) -> None:
        self._current = None
        self.failed.emit(self._path, _message(exc))
        self.idle.emit()


class LoadProgress(QWidget):
    """Status-bar widget: file name, a progress bar (by bytes, then busy while parsing), elapsed time, Cancel."""

    def __init__(self, loader: Loader, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("loadProgress")
        self.loader = loader
        self.label = QLabel()
        self.bar = QProgressBar()
        self.bar.setObjectName("loadProgressBar")
        self.bar.setMaximumWidth(200)
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setObjectName("loadCancel")
        self.cancel_button.clicked.connect(loader.cancel)
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        for w in (self.label, self.bar, self.cancel_button):
            layout.addWidget(w)
        loader.started.connect(self._started)
        loader.progress.connect(self._progress)
        loader.parse_progress.connect(self._parse_progress)
        loader.idle.connect(self._idle)
        self._name = ""
        self._t0 = 0.0
        self._parsing = False
        self.timer = QTimer(self)  # the parser is silent: tick the elapsed time ourselves
        self.timer.setInterval(250)
        self.timer.timeout.connect(self._tick)
        self.hide()

    def _idle(self) -> None:
        self.timer.stop()
        self.hide()

    def _tick(self) -> None:
        if self._parsing:
            self.label.setText(f"Parsing {self._name}… {time.monotonic() - self._t0:.1f} s")

    def _started(self, path: str) -> None:
        self._name = os.path.basename(path)
        self._t0 = time.monotonic()
        self._parsing = False
        self.timer.start()
        self.label.setText(f"Opening {self._name}")
        self.bar.setRange(0, 100)
        self.bar.setValue(0)
        self.show()

    def _parse_progress(self, done: int, total: int, elapsed: float) -> None:
        self._parsing = False  # real progress now: no need for the busy label
        self.bar.setRange(0, 1000)
        self.bar.setValue(int(1000 * done / max(total, 1)))
        self.label.setText(f"Parsing {self._name}: {100 * done / max(total, 1):.0f} %, {elapsed:.1f} s")

    def _progress(self, done: int, total: int, elapsed: float) -> None:
        if total:
            self.bar.setRange(0, 1000)
            self.bar.setValue(int(1000 * done / total))
            self.label.setText(f"Reading {self._name}: {done / 1e6:.1f} of {total / 1e6:.1f} MB")
        else:
            self.bar.setRange(0, 0)  # busy indicator: the parser reports no progress
            self._parsing = True
            self._tick()
