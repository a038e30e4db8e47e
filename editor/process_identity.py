"""Which process wrote a record, told apart from a later process that got the same process id.

Recovery files and "this file is open here" records name the editor that
wrote them, so that a second editor does not take a running editor's files
for a crash.  A process id alone is not enough: ids are reused, and after a
reboot a crashed editor's id commonly belongs to some other program, which
made crash recovery silently skip the work it should offer.  So a record
carries an :class:`Identity`: the pid plus the process's start time (Linux:
field 22 of ``/proc/PID/stat``, clock ticks since boot) and the boot id
(``/proc/sys/kernel/random/boot_id``), and the host name.  The writer counts
as alive only when all of them match a running process.

Without ``/proc`` the best the system offers is used: on macOS and the BSDs
``ps -o lstart=`` (start time, to the second, as seconds since the epoch) and
``sysctl -n kern.boottime`` (the boot time stands in for a boot id); where
neither exists (Windows) start time and boot id are None and the check falls
back to "a process with that pid exists".  Values are only ever compared on
the machine that wrote them.  Pure Python, no Qt: used by the editor and
testable on its own.
"""
from __future__ import annotations

import os
import re
import socket
import subprocess
import time
from dataclasses import asdict, dataclass
from typing import Any

PROC = "/proc"


@dataclass(frozen=True)
class Identity:
    """A process as a record remembers it. ``start_time`` and ``boot_id`` are None where the system has no /proc."""

    pid: int
    start_time: int | None = None
    boot_id: str | None = None
    host: str = ""

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: Any) -> Identity | None:
        """The identity a record holds; None when it holds none usable (then nobody can be said to own it).

        Reads both the current form (``pid``, ``start_time``, ``boot_id``, ``host`` keys) and the older sidecars
        that held a ``pid`` only, so recovery files written before this change are still judged."""
        if not isinstance(data, dict):
            return None
        try:
            pid = int(data["pid"])
        except (KeyError, TypeError, ValueError, OverflowError):
            return None
        start = data.get("start_time")
        boot = data.get("boot_id")
        host = data.get("host")
        return cls(pid, int(start) if isinstance(start, int) and not isinstance(start, bool) else None,
                   str(boot) if isinstance(boot, str) and boot else None, str(host) if isinstance(host, str) else "")


def _run(args: list[str]) -> str | None:
    """A system tool's output, or None when it is missing, fails or hangs (never an exception)."""
    try:
        done = subprocess.run(args, capture_output=True, text=True, timeout=2, check=False)
    except (OSError, subprocess.SubprocessError, ValueError):
        return None
    return done.stdout.strip() if done.returncode == 0 and done.stdout.strip() else None


def _has_proc() -> bool:
    return os.path.isdir(os.path.join(PROC, "self"))


def boot_id() -> str | None:
    """This boot's id (changes at every reboot), or None where the system does not tell."""
    try:
        with open(os.path.join(PROC, "sys", "kernel", "random", "boot_id"), encoding="ascii") as fh:
            return fh.read().strip() or None
    except (OSError, UnicodeDecodeError):
        pass
    if _has_proc() or os.name == "nt":
        return None
    boot = _run(["sysctl", "-n", "kern.boottime"])  # "{ sec = 1734490000, usec = 12 } Fri Dec 18 ..."
    found = re.search(r"sec\s*=\s*(\d+)", boot or "")
    return f"boottime-{found.group(1)}" if found else None


def start_time(pid: int) -> int | None:
    """When process ``pid`` started (clock ticks since boot), or None when it does not exist or /proc is absent.

    The command name (field 2) is in parentheses and may itself hold spaces and ')', so the fields are
    counted from the last ')'."""
    if pid <= 0:
        return None
    try:
        with open(os.path.join(PROC, str(pid), "stat"), "rb") as fh:
            stat = fh.read()
    except OSError:
        return None if _has_proc() or os.name == "nt" else _ps_start_time(pid)
    fields = stat[stat.rfind(b")") + 1:].split()
    # after the name: field 3 (state) is fields[0], so field 22 (starttime) is fields[19]
    try:
        return int(fields[19])
    except (IndexError, ValueError):
        return None


def _ps_start_time(pid: int) -> int | None:
    """Where there is no /proc: ``ps -o lstart=`` ("Fri Dec 18 03:18:11 2026") as whole seconds since the epoch."""
    text = _run(["ps", "-o", "lstart=", "-p", str(pid)])
    if text is None:
        return None
    try:
        return int(time.mktime(time.strptime(" ".join(text.split()), "%a %b %d %H:%M:%S %Y")))
    except (ValueError, OverflowError):
        return None


def host_name() -> str:
    try:
        return socket.gethostname()
    except OSError:
        return ""


def pid_exists(pid: int) -> bool:
    """Whether some process has this id now (it may be another program than the one that wrote a record)."""
    if pid <= 0:
        return False
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    except (OSError, OverflowError):  # OverflowError: a damaged record's pid no process can have
        return False
    return True


def of_pid(pid: int) -> Identity | None:
    """The identity of the running process ``pid`` on this machine, or None when there is none."""
    if not pid_exists(pid):
        return None
    return Identity(pid, start_time(pid), boot_id(), host_name())


def current() -> Identity:
    """This process."""
    pid = os.getpid()
    return Identity(pid, start_time(pid), boot_id(), host_name())


def is_running(recorded: Identity | None) -> bool:
    """Whether the process a record names is still running.

    * No identity: nobody owns the record (False).
    * Another host: it cannot be checked from here, so it is assumed running (a record on a shared folder is
      not taken from an editor on another machine).
    * Recorded boot id differs from this boot's: that process ended with the previous boot.
    * Otherwise the pid must exist and, when both sides know it, have the recorded start time: a pid that now
      belongs to a later process does not count.
    """
    if recorded is None:
        return False
    if recorded.host and recorded.host != host_name():
        return True
    if recorded.boot_id is not None:
        now = boot_id()
        if now is not None and now != recorded.boot_id:
            return False
    if not pid_exists(recorded.pid):
        return False
    if recorded.start_time is None:
        return True  # an old record, or a system without /proc: the pid is all there is
    started = start_time(recorded.pid)
    return started is None or started == recorded.start_time
