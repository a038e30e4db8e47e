"""Both readers fold BeginGroup ... EndGroup with the one builder of io/groups.py: same tree, same findings."""
from __future__ import annotations

from tests.io.test_fuzz import KDIF, binfile, obj, txt
from threedmf.io import read_bytes
from threedmf.model import UnknownNode, first_difference


def _messages(doc) -> list[str]:
    return sorted(f.message for f in doc.findings)


def test_binary_and_text_fold_the_same_group_structure_with_the_same_findings():
    # a stray EndGroup, a closed group holding an open one, and a group left open at the end of the file
    binary = binfile(obj("endg"), obj("bgng", obj("dspg")), obj("bgng", obj("dspg")), KDIF, obj("endg"), KDIF,
                     obj("bgng", obj("dspg")), KDIF)
    text = txt("EndGroup ( )\nBeginGroup ( DisplayGroup ( ) )\nBeginGroup ( DisplayGroup ( ) )\nDiffuseColor ( 1 0 0 )\n"
               "EndGroup ( )\nDiffuseColor ( 1 0 0 )\nBeginGroup ( DisplayGroup ( ) )\nDiffuseColor ( 1 0 0 )\n")
    a, b = read_bytes(binary), read_bytes(text)
    assert first_difference(a, b) is None
    assert _messages(a) == _messages(b) == sorted([
        "EndGroup without a matching BeginGroup (kept verbatim)",
        "group not closed by EndGroup before the end of the file",
        "group not closed by EndGroup before the end of the file",
    ])
    stray, outer = a.roots
    inner, _, last = outer.members
    assert isinstance(stray, UnknownNode)
    assert inner.closed is True and outer.closed is False and last.closed is False
    assert [f.path for f in sorted(a.findings, key=lambda f: f.message)][0] == "0"


def test_text_endgroup_closes_a_container_that_lacks_its_paren():
    """The repair a real Quesa file (WriteSwitchStyle) needs: the EndGroup belongs to the group around the container."""
    doc = read_bytes(txt("BeginGroup ( DisplayGroup ( ) )\nContainer ( DiffuseColor ( 1 0 0 ) Type ( -1 \"x\" )\n"
                         "EndGroup ( )\nDiffuseColor ( 0 1 0 )\n"))
    group = doc.roots[0]
    assert group.closed is True and len(group.members) == 1 and len(doc.roots) == 2
    assert any("missing ')'" in f.message for f in doc.findings)
