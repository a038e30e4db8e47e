"""Reference IDs and TOC contents, regenerated from the tree on every save.

Shared by both writers.  A node gets a reference ID when some :class:`Ref`
points at it (or it was listed in the file's TOC and is still in the tree).
IDs read from the file are kept when still unique, so an unmodified file
saves with the same IDs; new shared objects get the next free numbers.
A target that is no longer defined anywhere in the tree is written in full
at its first reference (the Quesa writer's "first use inline" rule).
"""
from __future__ import annotations

from dataclasses import dataclass, field

from threedmf.model.document import Document
from threedmf.model.node import Node, Ref


@dataclass
class RefPlan:
    ids: dict[int, int] = field(default_factory=dict)  # id(node) -> refID
    nodes: dict[int, Node] = field(default_factory=dict)  # id(node) -> node
    inline_at_ref: set[int] = field(default_factory=set)  # targets written in full at their first Ref
    entry_type: int = 1
    ref_seed: int = 1
    type_seed: int = -1
    toc_position: int | None = None

    def toc_entries(self) -> list[tuple[int, Node]]:
        return sorted(((rid, self.nodes[key]) for key, rid in self.ids.items()), key=lambda e: e[0])


MAX_REF_ID = 0xFFFFFFFF  # reference IDs and the reference seed are Uns32


def plan_references(doc: Document) -> RefPlan:
    plan = RefPlan()
    if doc.is_stream:
        return plan
    defined: set[int] = set()
    for node in doc.nodes():
        if not isinstance(node, Ref):
            defined.add(id(node))
    targets: list[Node] = []
    seen: set[int] = set()
    listed: list[Node] = []
    pending = list(doc.nodes())
    pending.reverse()  # a stack in file order
    while pending:
        node = pending.pop()
        if isinstance(node, Ref):
            t = node.target
            if t is not None and id(t) not in seen:
                seen.add(id(t))
                targets.append(t)
                if id(t) not in defined:
                    plan.inline_at_ref.add(id(t))
                    defined.add(id(t))
                    pending.extend(reversed(list(t.iter_tree())))
        elif node.in_toc and id(node) not in seen:
            seen.add(id(node))
            listed.append(node)
    # an unresolved Reference is written with its own ID: no target may take that ID, or it would resolve
    dangling = {node.ref_id for node in doc.nodes() if isinstance(node, Ref) and node.target is None and node.ref_id}
    used: set[int] = set()
    fresh: list[Node] = []
    for node in targets + listed:
        rid = node.ref_id
        if rid is not None and 0 < rid <= MAX_REF_ID and rid not in used and rid not in dangling:
            used.add(rid)
            plan.ids[id(node)] = rid
            plan.nodes[id(node)] = node
        else:
            fresh.append(node)
    taken = used | dangling
    next_id = max(taken, default=0) + 1
    if next_id > MAX_REF_ID:
        next_id = 1  # IDs are Uns32: look for free ones from the bottom
    for node in fresh:
        while next_id in taken:
            next_id += 1
        taken.add(next_id)
        used.add(next_id)
        plan.ids[id(node)] = next_id
        plan.nodes[id(node)] = node
    max_id = min(max(taken, default=0), MAX_REF_ID - 1)
    toc = doc.toc
    if toc is not None:
        plan.entry_type = toc.entry_type
        plan.type_seed = toc.type_seed
        plan.ref_seed = min(max(toc.ref_seed or 0, max_id + 1), MAX_REF_ID)
        plan.toc_position = min(toc.position, len(doc.roots)) if toc.position is not None else len(doc.roots)
    else:
        plan.ref_seed = max_id + 1
        plan.toc_position = len(doc.roots) if plan.ids else None
    if not plan.ids and (toc is None):
        plan.toc_position = None
    return plan


def link_references(entries: dict[int, "Node | str"], refs: list[Ref], note) -> None:
    """Mark TOC targets and point every Reference at its target (both readers).

    ``entries`` maps each refID of the TOC to the node it names, or to the
    reason it names none; ``note(severity, message, offset)`` records a finding.
    """
    for ref_id, target in entries.items():
        if isinstance(target, Node):
            target.in_toc = True
            target.ref_id = ref_id
    for ref in refs:
        target = entries.get(ref.ref_id)
        if target is None:
            note("warning", f"Reference {ref.ref_id} is not in the table of contents (left unresolved)", ref.loc)
        elif not isinstance(target, Node):
            note("warning", f"Reference {ref.ref_id} {target} (left unresolved)", ref.loc)
        elif target is ref:
            note("warning", f"Reference {ref.ref_id} points at itself (left unresolved)", ref.loc)
        else:
            ref.target = target
