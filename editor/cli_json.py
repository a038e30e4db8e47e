"""Machine-readable output of ``3dmf info/tree/validate --json`` and the target check of ``validate --target``.

Why a module of its own: the command line (``editor/cli.py``) keeps its human output; scripts that check
whole game folders need stable keys instead.  Each document carries a ``schema`` name with a version
number so a script can tell what it reads.  No Qt, no VTK: only the model and io layers.

Schemas (every key always present; ``null`` where a value does not apply):

``3dmf-info/1``: file, bytes, encoding, byteorder, version [major, minor], flags (int), flag_names,
objects, top_level, references, toc ({entry_type, tables} or null), trailing_bytes,
bounds ({min, max, space: "world"|"object"} or null), types {name: count},
findings {errors, warnings, notes, items: [finding]}, scene ({draw_items, findings} or null),
models [model] (the game's numbering: see :func:`threedmf.model.targets.models`).

``3dmf-tree/1``: file, nodes [{path, depth, role: "root"|"child"|"member", type, label, summary, offset}].

``3dmf-validate/1``: target (profile name or null), ok (no file has errors), refused (files the target
would refuse, 0 without a target), files [{file, ok, readable, errors, warnings, refused (bool or null),
models ([model] or null), findings [finding]}].

finding: {severity, message, path, offset, line, column, rule (target rule id or null), source
("read"|"validate"|"target: NAME")}.  model: {index, path, meshes, mesh_paths, triangles, points,
textured_meshes}.
"""
from __future__ import annotations

from typing import Any

from threedmf.model.findings import ERROR, WARNING, Finding, Location
from threedmf.model.targets import rule_of

INFO_SCHEMA = "3dmf-info/1"
TREE_SCHEMA = "3dmf-tree/1"
VALIDATE_SCHEMA = "3dmf-validate/1"



def finding_dict(f: Finding, source: str) -> dict[str, Any]:
    return {"severity": f.severity, "message": f.message, "path": f.path, "offset": f.offset, "line": f.line,
            "column": f.column, "rule": rule_of(f), "source": source}


def located(doc, findings: list[Finding]) -> list[Finding]:
    """Target findings carry a node's source offset; in a text file add its line and column, as validate prints."""
    if doc.encoding == "binary" or not doc.path:
        return findings
    from pathlib import Path

    from threedmf.io.text_lex import LineMap

    try:
        lines = LineMap(Path(doc.path).read_bytes())
    except OSError:
        return findings
    out = []
    for f in findings:
        if f.offset is not None and f.line is None and f.path:
            line, col = lines.locate(f.offset)
            f = Finding(f.severity, f.message, f.path, Location(offset=f.offset, line=line, column=col))
        out.append(f)
    return out


def target_findings(doc, target: str) -> list[Finding]:
    """The findings of :func:`tagged_target_findings` without their sources."""
    return [f for f, _ in tagged_target_findings(doc, target)]


def tagged_target_findings(doc, target: str) -> list[tuple[Finding, str]]:
    """The document's read errors (the game's fixed-layout parser fails on them too) plus the target check,
    each with its source ("read" or "target: NAME")."""
    from threedmf.model import targets

    profile = targets.PROFILES[target]
    read_errors = [(f, "read") for f in doc.findings if f.severity == ERROR]
    source = f"target: {target}"
    return read_errors + [(f, source) for f in located(doc, targets.check(doc, profile, source_path=doc.path))]


def info_json(doc, path: str, size: int, scene) -> dict[str, Any]:
    from threedmf.model import targets
    from threedmf.model.primitives import flag_keywords
    from threedmf.model.summary import document_bounds

    counts = doc.type_counts()
    world = scene.bounds() if scene is not None else None
    bounds = world or document_bounds(doc)
    errors = sum(1 for f in doc.findings if f.severity == ERROR)
    warnings = sum(1 for f in doc.findings if f.severity == WARNING)
    return {
        "schema": INFO_SCHEMA, "file": path, "bytes": size, "encoding": doc.encoding,
        "byteorder": doc.byteorder if doc.encoding == "binary" else None,
        "version": list(doc.version), "flags": int(doc.flags),
        "flag_names": flag_keywords("MetafileFlags", doc.flags) or str(doc.flags),
        "objects": sum(counts.values()), "top_level": len(doc.roots), "references": counts.get("Reference", 0),
        "toc": None if doc.toc is None else {"entry_type": doc.toc.entry_type, "tables": doc.toc.chained},
        "trailing_bytes": len(doc.trailing or b""),
        "bounds": None if bounds is None else {"min": [float(v) for v in bounds[0]], "max": [float(v) for v in bounds[1]],
                                               "space": "world" if world is not None else "object"},
        "types": dict(sorted(counts.items())),
        "findings": {"errors": errors, "warnings": warnings, "notes": len(doc.findings) - errors - warnings,
                     "items": [finding_dict(f, "read") for f in located(doc, list(doc.findings))]},
        "scene": None if scene is None else {"draw_items": len(scene.items), "findings": len(scene.findings)},
        "models": [m.as_dict() for m in targets.models(doc)],
    }


def tree_json(doc, path: str, max_depth: int | None) -> dict[str, Any]:
    from threedmf.model.paths import format_path, parse_step
    from threedmf.model.summary import describe

    nodes = []
    for p, node in doc.walk():
        depth = len(p) - 1
        if max_depth is not None and depth > max_depth:
            continue
        role = "root" if depth == 0 else ("member" if parse_step(p[-1])[0] == "members" else "child")
        nodes.append({"path": format_path(p), "depth": depth, "role": role, "type": node.type_name,
                      "label": node.label, "summary": describe(node) or "", "offset": node.loc})
    return {"schema": TREE_SCHEMA, "file": path, "nodes": nodes}


def validate_entry(path: str, doc, findings: list[tuple[Finding, str]], target: str | None,
                   readable: bool = True) -> dict[str, Any]:
    from threedmf.model import targets

    errors = sum(1 for f, _ in findings if f.severity == ERROR)
    return {"file": path, "ok": errors == 0, "readable": readable, "errors": errors,
            "warnings": sum(1 for f, _ in findings if f.severity == WARNING),
            "refused": (errors > 0) if target else None,
            "models": [m.as_dict() for m in targets.models(doc, targets.PROFILES[target])] if target and doc is not None else None,
            "findings": [finding_dict(f, src) for f, src in findings]}


def validate_json(entries: list[dict[str, Any]], target: str | None) -> dict[str, Any]:
    return {"schema": VALIDATE_SCHEMA, "target": target, "ok": all(e["ok"] for e in entries),
            "refused": sum(1 for e in entries if e["refused"]), "files": entries}
