"""model.paths: one spelling of paths for parsing, formatting, places and document order."""
from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from threedmf.model import commands
from threedmf.model.document import Document
from threedmf.model.node import new
from threedmf.model.paths import (PathError, format_path, is_within, join_path, order_key, outermost, parse_path,
                                  parse_step, sort_paths, split_path, step)

steps = st.one_of(st.integers(0, 30).map(str), st.tuples(st.sampled_from("cm"), st.integers(0, 30)).map(lambda t: f"{t[0]}{t[1]}"))
paths = st.tuples(st.integers(0, 30).map(str)).flatmap(lambda head: st.lists(steps.filter(lambda s: not s.isdigit()), max_size=4)
                                                        .map(lambda rest: head + tuple(rest)))


@given(paths)
@settings(max_examples=60, deadline=None)
def test_text_form_round_trips(path):
    assert parse_path(format_path(path)) == path
    assert parse_path("/" + format_path(path) + "/") == path  # stray slashes are ignored


@given(paths.filter(lambda p: len(p) > 0))
@settings(max_examples=60, deadline=None)
def test_split_and_join_are_inverse(path):
    parent, slot, index = split_path(path)
    assert join_path(parent, slot, index) == path
    assert step(slot, index) == path[-1] and parse_step(path[-1]) == (slot, index)


def test_bad_places_are_refused_with_the_step():
    with pytest.raises(PathError, match="empty path"):
        split_path(())
    with pytest.raises(PathError, match="'r'"):
        split_path(("0", "m1", "r"))
    with pytest.raises(PathError, match="'x3'"):
        parse_step("x3")
    # the commands module keeps its names and refuses as a CommandError
    with pytest.raises(commands.CommandError):
        commands.split_path(("0", "q"))
    assert commands.parse_path is parse_path and commands.join_path is join_path


def test_order_is_the_order_walk_visits_objects():
    doc = Document(roots=[new("DisplayGroup", children=[new("DisplayGroupState")],
                              members=[new("Box") for _ in range(12)]), new("Triangle")])
    walked = [p for p, _ in doc.walk()]
    shuffled = list(reversed(walked))
    assert sort_paths(shuffled) == walked  # numbers compare numerically: m10 after m2, children before members
    assert sort_paths(shuffled, reverse=True) == shuffled
    assert order_key(("0", "m2")) < order_key(("0", "m10")) and order_key(("0", "c5")) < order_key(("0", "m0"))
    assert order_key(("0", "bogus")) > order_key(("0", "m9"))  # a malformed step sorts last, never raises


def test_outermost_keeps_only_the_top_of_each_subtree():
    chosen = [("1",), ("0", "m3"), ("0", "m3", "c0"), ("0",), ("0", "m3"), ("2", "c1", "m0")]
    assert outermost(chosen) == [("0",), ("1",), ("2", "c1", "m0")]
    assert outermost([("0", "m1"), ("0", "m10")]) == [("0", "m1"), ("0", "m10")]  # m1 is no prefix of m10
    assert is_within(("0", "m1", "c0"), ("0", "m1")) and not is_within(("0", "m10"), ("0", "m1"))
