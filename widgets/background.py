"""One way to run work off the UI thread: a callable in a worker thread, its outcome back on the UI thread.

The file loader, the 3D view's scene build and the pick-index warm-up all
need the same thing: start a job, let it report progress, stop caring when
the user cancels or a newer request supersedes it, and get its result (or its
error) delivered on the UI thread where widgets may be touched.  A
:class:`Task` does that::

    task = Task(job, name="scene build")      # job(control) -> result, runs in the worker
    task.progress.connect(show)               # whatever job calls control.report(value) with
    task.succeeded.connect(install)           # the job's return value
    task.failed.connect(complain)             # the exception it raised
    task.start()
    ...
    task.cancel()                             # nothing more is delivered; the job sees control.cancelled

The job gets a :class:`Control`: ``cancelled`` to poll, ``check()`` to raise
:class:`TaskCancelled` at a safe point, ``report(value)`` for progress.  After
``cancel()`` no ``progress``, ``succeeded`` or ``failed`` signal arrives, even
from work already queued; ``ended`` always does once the worker has stopped.

Signals reach the UI thread through a relay object that lives there; the
worker never owns the last reference to any Qt object (a running task is kept
in a module registry until the UI thread has seen it end), so a task that is
abandoned, or whose owner closes, is torn down safely.
"""
from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QObject, Signal


class TaskCancelled(Exception):
    """Raised by :meth:`Control.check` (or by a job itself) to stop once the task is cancelled."""


class Control:
    """What a running job sees of its task."""

    def __init__(self, task: "Task"):
        self._task = task

    @property
    def cancelled(self) -> bool:
        return self._task._cancel.is_set()

    def check(self) -> None:
        """Raise :class:`TaskCancelled` if the task was cancelled (call between steps of the work)."""
        if self._task._cancel.is_set():
            raise TaskCancelled

    def report(self, value: Any) -> None:
        """Send a progress report to the UI thread (dropped once the task is cancelled)."""
        if not self._task._cancel.is_set():
            self._task._relay.emit(("progress", value))


_RUNNING: set["Task"] = set()  # started tasks the UI thread has not yet seen end


class Task(QObject):
    """A job run once in a worker thread; create, connect and start it on the UI thread."""

    progress = Signal(object)  # a value the job reported
    succeeded = Signal(object)  # the job's result
    failed = Signal(object)  # the exception the job raised (never TaskCancelled, never after cancel)
    ended = Signal()  # the worker has stopped, whatever happened (always delivered)
    _relay = Signal(object)  # worker -> UI thread, queued

    def __init__(self, job: Callable[[Control], Any], name: str = "background task", parent: QObject | None = None):
        super().__init__(parent)
        self.job = job
        self.name = name
        self.result: Any = None  # set by the worker before it signals
        self.error: BaseException | None = None
        self._cancel = threading.Event()
        self._done = threading.Event()
        self._delivered = False
        self._thread: threading.Thread | None = None
        self._relay.connect(self._on_relay)

    # -- UI thread ----------------------------------------------------------------------------
    def start(self) -> "Task":
        if self._thread is not None:
            raise RuntimeError(f"{self.name} was started already")
        _RUNNING.add(self)
        self._thread = threading.Thread(target=_run, args=(self,), name=self.name, daemon=True)
        self._thread.start()
        return self

    def cancel(self) -> None:
        """Stop caring: the job is told (``Control.cancelled``) and nothing but ``ended`` is delivered."""
        self._cancel.set()

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    @property
    def running(self) -> bool:
        """Whether the worker is still working (a cancelled job may still be finishing its step)."""
        return self._thread is not None and not self._done.is_set()

    def wait(self, ms: int | None = None) -> bool:
        """Block until the worker has finished (at most ``ms`` milliseconds); False if it has not."""
        if self._thread is None:
            return True
        self._thread.join(None if ms is None else ms / 1000.0)
        return not self._thread.is_alive()

    def deliver(self) -> bool:
        """Deliver a finished job's outcome now (instead of on the next event-loop turn); True if it was."""
        if not self._done.is_set() or self._delivered:
            return False
        self._delivered = True
        if self._cancel.is_set():
            return False
        if self.error is not None:
            self.failed.emit(self.error)
        else:
            self.succeeded.emit(self.result)
        return True

    def _on_relay(self, message: tuple) -> None:
        kind = message[0]
        if kind == "progress":
            if not self._cancel.is_set() and not self._delivered:
                self.progress.emit(message[1])
            return
        self.deliver()
        if self._thread is not None:
            self._thread.join()  # it has sent its last message; its last reference to us goes now
        _RUNNING.discard(self)
        self.ended.emit()


def _run(task: Task) -> None:
    """Worker thread: run the job, keep its outcome, tell the UI thread."""
    try:
        task.result = task.job(Control(task))
    except TaskCancelled:
        pass
    except BaseException as exc:  # noqa: BLE001 - every failure is delivered to the UI thread as a value
        if not task._cancel.is_set():
            task.error = exc
    finally:
        task._done.set()
        task._relay.emit(("end", None))


def run_in_background(job: Callable[[Control], Any], name: str = "background task", **signals: Callable) -> Task:
    """Start ``job`` in a worker, connecting ``progress=``, ``succeeded=``, ``failed=``, ``ended=`` callbacks."""
    task = Task(job, name)
    for signal_name, slot in signals.items():
        getattr(task, signal_name).connect(slot)
    return task.start()


def running_tasks() -> int:
    """How many started tasks have not yet been seen to end on the UI thread (tests, shutdown)."""
    return len(_RUNNING)


__all__ = ["Control", "Task", "TaskCancelled", "run_in_background", "running_tasks"]
