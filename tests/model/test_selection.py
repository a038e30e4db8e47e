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


def test_a_batch_reports_one_difference_and_one_part_change():
    sel = Selection()
    sel.set([("0",), ("1",)])
    log, parts = [], []
    sel.connect(lambda added, removed: log.append((added, removed)))
    sel.connect_part(parts.append)
    face = PartRef(("2",), "face", 3)
    with sel.batch():
        sel.set([("2",)])
        sel.add([("3",)])
        with sel.batch():  # nested: only the outermost reports
            sel.remove([("3",)])
            sel.set_part(face)
        assert log == [] and parts == []
    assert log == [((("2",),), (("0",), ("1",)))] and parts == [face]
    with sel.batch():  # back where it began: nothing to report
        sel.set([("9",)])
        sel.set([("2",)])
    assert len(log) == 1


def test_click_rules():
    from threedmf.model.selection import click_result

    a, b = ("0",), ("1", "m2")
    fa, fb = PartRef(a, "face", 1), PartRef(a, "face", 2)
    assert click_result([a], [fa], b, None) == ([b], [])  # a plain click replaces
    assert click_result([a], [], b, fb) == ([b], [fb])
    assert click_result([a], [], b, None, toggle=True) == ([a, b], [])  # Ctrl toggles
    assert click_result([a, b], [], b, None, toggle=True) == ([a], [])
    assert click_result([a], [fa], b, None, extend=True) == ([a, b], [])  # Shift adds, parts dropped
    assert click_result([a], [fa], a, fb, extend=True) == ([a], [fa, fb])  # Shift adds a part
    assert click_result([a], [fa, fb], a, fa, toggle=True) == ([a], [fb])  # Ctrl toggles a part
    assert click_result([], [], a, fa, toggle=True) == ([a], [fa])  # its object joins the selection
    assert click_result([a], [fa], None, None) == ([], [])  # empty space clears
    assert click_result([a], [fa], None, None, extend=True) == ([a], [fa])  # ...unless a modifier is held


def test_a_click_is_one_report():
    sel = Selection()
    sel.set([("0",)])
    log, parts = [], []
    sel.connect(lambda added, removed: log.append((added, removed)))
    sel.connect_part(parts.append)
    face = PartRef(("1",), "face", 0)
    sel.click(("1",), face)
    assert log == [((("1",),), (("0",),))] and parts == [face]
    sel.select_box([("2",)], [PartRef(("2",), "face", 1)], extend=True)
    assert sel.paths == (("1",), ("2",)) and len(log) == 2 and len(parts) == 2


def test_adding_a_second_part_is_reported_although_the_first_stays():
    sel = Selection()
    a, b = PartRef(("0",), "face", 1), PartRef(("0",), "face", 2)
    sel.click(("0",), a)
    seen = []
    sel.connect_part(seen.append)
    sel.click(("0",), b, extend=True)  # the overlay must redraw both faces
    assert sel.parts == (a, b) and seen == [a]


def test_drop_stale_keeps_paths_that_still_name_their_object():
    from threedmf.model.commands import Delete, History, Insert
    from threedmf.model.document import Document
    from threedmf.model.node import new

    doc = Document(roots=[new("DisplayGroup", members=[new("Triangle"), new("DiffuseColor"), new("Box")])])

    def resolve(path):
        try:
            return doc.node_at(path)
        except (KeyError, IndexError, ValueError):
            return None

    sel = Selection(resolve)
    log = []
    sel.connect(lambda added, removed: log.append((added, removed)))
    sel.set([("0", "m0"), ("0", "m2")])
    sel.set_part(PartRef(("0", "m2"), "face", 0))
    History(doc).push(Delete("0/m1"))
    sel.drop_stale()
    assert sel.paths == (("0", "m0"),) and sel.part is None  # 0/m2 names nothing now
    assert log[-1] == ((), (("0", "m2"),))
    sel.set([("0", "m1")])  # the Box, shifted up
    History(doc).push(Insert("0", "members", 0, new("Triangle")))
    sel.drop_stale()
    assert sel.paths == ()  # 0/m1 is now the first Triangle, not the Box
    blind = Selection()  # without resolve there is nothing to judge by: paths stay
    blind.set([("5",)])
    blind.drop_stale()
    assert blind.paths == (("5",),)
