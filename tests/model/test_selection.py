"""The selection model: ordered paths, (added, removed) diffs, parts, and dropping stale paths."""
from __future__ import annotations

from threedmf.model.selection import PartRef, Selection


def test_set_reports_only_the_difference():
    sel = Selection()
    log = []
    sel.connect(lambda added, removed: log.append((added, removed)))
    sel.set([("0",), ("1",)])
    sel.set([("1",), ("2",)])
    sel.set([("1",), ("2",)])  # no change: no event
    assert log == [((("0",), ("1",)), ()), ((("2",),), (("0",),))]
    assert sel.current == ("2",) and ("1",) in sel and len(sel) == 2


def test_add_remove_toggle_keep_order_and_uniqueness():
    sel = Selection()
    sel.add([("3",), ("3",), ("1",)])
    assert sel.paths == (("3",), ("1",))
    sel.toggle(("3",))
    assert sel.paths == (("1",),)
    sel.toggle(("0", "m2"))
    assert sel.current == ("0", "m2")
    sel.remove([("1",)])
    assert sel.paths == (("0", "m2"),)


def test_retain_drops_paths_and_their_part():
    sel = Selection()
    parts = []
    sel.connect_part(parts.append)
    sel.set([("0",), ("1",)])
    sel.set_part(PartRef(("1",), "face", 4))
    sel.retain(lambda p: p != ("1",))
    assert sel.paths == (("0",),) and sel.part is None
    assert parts == [PartRef(("1",), "face", 4), None]


def test_several_parts_from_a_box_and_the_first_as_the_part():
    sel = Selection()
    seen = []
    sel.connect_part(seen.append)
    parts = [PartRef(("0",), "face", 1), PartRef(("0",), "face", 5)]
    sel.set_parts(parts)
    assert sel.parts == tuple(parts) and sel.part == parts[0] and seen == [parts[0]]
    sel.set_part(None)
    assert sel.parts == () and seen[-1] is None
