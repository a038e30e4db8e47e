"""Process identity (pid + start time + boot id + host) and the open-file records built on it; no Qt needed."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from threedmf.editor import file_owners, process_identity
from threedmf.editor.file_owners import OpenFileRecords, describe, real_path
from threedmf.editor.process_identity import Identity, current, is_running

HAS_PROC = os.path.exists(f"/proc/{os.getpid()}/stat")
needs_proc = pytest.mark.skipif(not HAS_PROC, reason="no /proc on this system: start times are not available")


def gone_pid() -> int:
    """A process id that certainly belongs to no process now: a child that has been reaped."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def fake_proc(tmp_path, monkeypatch, pid: int, stat: bytes, boot: str = "boot-1") -> None:
    (tmp_path / str(pid)).mkdir(parents=True)
    (tmp_path / str(pid) / "stat").write_bytes(stat)
    (tmp_path / "sys" / "kernel" / "random").mkdir(parents=True)
    (tmp_path / "sys" / "kernel" / "random" / "boot_id").write_text(boot + "\n")
    monkeypatch.setattr(process_identity, "PROC", str(tmp_path))


def test_start_time_is_field_22_counted_after_the_command_name(tmp_path, monkeypatch):
    # a command name holding spaces and ')' must not shift the fields
    fields = " ".join(str(n) for n in range(3, 30))  # field n holds the number n (field 3, the state, included)
    fake_proc(tmp_path, monkeypatch, 4242, f"4242 (evil) name) ( x) {fields}\n".encode())
    assert process_identity.start_time(4242) == 22
    assert process_identity.boot_id() == "boot-1"
    assert process_identity.start_time(4243) is None  # no such process
    (tmp_path / "4244").mkdir()
    (tmp_path / "4244" / "stat").write_bytes(b"4244 (short) S 1 2")
    assert process_identity.start_time(4244) is None  # damaged: no number there, never an exception
    assert process_identity.start_time(0) is None and process_identity.start_time(-5) is None


@needs_proc
def test_this_process_is_running_and_a_reused_pid_is_not():
    me = current()
    assert me.pid == os.getpid() and me.start_time is not None and me.boot_id
    assert is_running(me)
    assert not is_running(replace(me, start_time=me.start_time + 1)), "same pid, later process: not the writer"
    assert not is_running(replace(me, boot_id="00000000-0000-0000-0000-000000000000")), "written before a reboot"
    # pid 1 exists (init) but was not our editor: a record naming pid 1 with another start time is not running
    init = process_identity.start_time(1)
    if init is not None:
        assert not is_running(Identity(1, init + 12345, me.boot_id, me.host))
        assert is_running(Identity(1, init, me.boot_id, me.host))


def test_a_gone_process_and_no_identity_are_not_running():
    pid = gone_pid()
    assert not is_running(Identity(pid, None, None, process_identity.host_name()))
    me = current()
    assert not is_running(Identity(pid, me.start_time, me.boot_id, me.host))
    assert not is_running(None)


def test_old_records_with_a_pid_only_fall_back_to_the_pid_check():
    assert is_running(Identity.from_json({"pid": os.getpid()}))
    assert not is_running(Identity.from_json({"pid": gone_pid()}))


def test_a_record_from_another_host_cannot_be_checked_and_counts_as_running():
    assert is_running(Identity(gone_pid(), 1, "other-boot", "some-other-machine.invalid"))


def test_identity_round_trips_through_json():
    me = current()
    assert Identity.from_json(json.loads(json.dumps(me.to_json()))) == me


@settings(max_examples=60, deadline=None)
@given(st.one_of(st.none(), st.integers(), st.text(max_size=5), st.lists(st.integers(), max_size=2),
                 st.dictionaries(st.sampled_from(["pid", "start_time", "boot_id", "host"]),
                                 st.one_of(st.none(), st.booleans(), st.integers(-2, 2 ** 70), st.text(max_size=6),
                                           st.floats(allow_nan=True)), max_size=4)))
def test_any_record_content_gives_an_identity_or_none_and_never_raises(data):
    identity = Identity.from_json(data)
    assert identity is None or isinstance(identity.pid, int)
    if identity is not None and identity.pid > 2 ** 40:
        assert not is_running(replace(identity, host=""))


# -- open-file records ----------------------------------------------------------------------------------
def test_a_second_window_sees_the_first_and_every_spelling_of_the_file_meets(tmp_path):
    target = tmp_path / "scene.3dmf"
    target.write_bytes(b"x")
    link = tmp_path / "link.3dmf"
    link.symlink_to(target)
    first, second = OpenFileRecords(tmp_path / "open"), OpenFileRecords(tmp_path / "open")
    assert first.claim(target) == []
    [other] = second.claim(str(tmp_path / "." / "link.3dmf"))  # a symlink, spelled oddly: the same file
    assert other.pid == os.getpid() and other.record.exists()
    assert real_path(link) == real_path(target) == first.claimed
    assert describe("scene.3dmf", [other]) == (
        f"scene.3dmf is also open in another 3DMF Studio window (pid {os.getpid()}, this process)")
    [back] = first.others(target)
    assert back.record != other.record
    second.release()
    assert first.others(target) == []
    first.claim(tmp_path / "elsewhere.3dmf")  # opening another file drops the claim on the first one
    assert OpenFileRecords(tmp_path / "open").claim(target) == []


def test_records_of_ended_editors_and_damaged_records_are_ignored_and_removed(tmp_path):
    folder = tmp_path / "open"
    target = tmp_path / "scene.3dmf"
    first = OpenFileRecords(folder)
    first.claim(target)
    crashed = json.loads(first._mine.read_text())
    crashed["owner"]["pid"] = gone_pid()
    stale = first._mine.with_name(first._mine.name.replace(first.token, "deadbeef0000"))
    stale.write_text(json.dumps(crashed))
    damaged = first._mine.with_name(first._mine.name.replace(first.token, "damaged00000"))
    damaged.write_text("{not json")
    if HAS_PROC:  # the pid is running (us), the start time is not ours: a reused pid
        reused = json.loads(first._mine.read_text())
        reused["owner"]["start_time"] += 1
        reused_record = first._mine.with_name(first._mine.name.replace(first.token, "reused000000"))
        reused_record.write_text(json.dumps(reused))
    second = OpenFileRecords(folder)
    [only] = second.claim(target)
    assert only.record == first._mine
    assert sorted(p.name for p in folder.iterdir()) == sorted([first._mine.name, second._mine.name])


def test_records_in_a_folder_that_cannot_be_written_do_not_raise(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    records = OpenFileRecords(blocker / "open")
    assert records.claim(tmp_path / "scene.3dmf") == []
    records.release()


def test_describe_counts_several_windows():
    me = current()
    owners = [file_owners.Owner(me, 1.0, file_owners.Path("a")), file_owners.Owner(replace(me, pid=7), 2.0,
                                                                                    file_owners.Path("b"))]
    text = describe("f.3dmf", owners)
    assert text.startswith("f.3dmf is also open in 2 other 3DMF Studio windows (") and "pid 7" in text


def test_without_proc_ps_and_sysctl_stand_in(tmp_path, monkeypatch):
    monkeypatch.setattr(process_identity, "PROC", str(tmp_path / "no-proc"))
    monkeypatch.setattr(process_identity.os, "name", "posix")
    answers = {
        "ps": "Fri Dec 18 03:18:11 2026",
        "sysctl": "{ sec = 1734490000, usec = 12 } Fri Dec 18 02:00:00 2026",
    }
    monkeypatch.setattr(process_identity, "_run", lambda args: answers.get(args[0]))
    started = process_identity.start_time(os.getpid())
    assert started == int(__import__("time").mktime((2026, 12, 18, 3, 18, 11, 0, 0, -1)))
    assert process_identity.boot_id() == "boottime-1734490000"
    me = current()
    assert is_running(me) and not is_running(replace(me, start_time=started + 1))
    answers.clear()  # no ps, no sysctl (or they failed): pid only
    assert process_identity.start_time(os.getpid()) is None and process_identity.boot_id() is None
    assert is_running(Identity(os.getpid(), None, None, me.host))


def test_a_missing_or_hanging_tool_is_none(monkeypatch):
    assert process_identity._run(["/nonexistent/tool-3dmf"]) is None
    assert process_identity._run([sys.executable, "-c", "import sys; sys.exit(3)"]) is None
