"""Text 3DMF writer in the QuickDraw 3D style (format digest §2.11).

One object per line when short; multi-line data indented one tab deeper;
labels only on shared objects (with a TOC at the end); strings escaped; hex
blobs 16 bytes per line; floats in the shortest form that reads back to the
same float32 bits.  Bulk arrays are formatted by numpy in one pass.
"""
from __future__ import annotations

import numpy as np

from threedmf.model.catalogue import RAGGED, Field
from threedmf.model.document import Document
from threedmf.model.findings import WARNING, Finding
from threedmf.model.attribute_arrays import UnsizedAttributeArray, attribute_array_shape
from threedmf.model.layouts import choose_layout, derive_counts
from threedmf.model.node import Node, Ref, UnknownNode
from threedmf.model.paths import CHILD_FMT, MEMBER_FMT, ROOT_FMT, format_path
from threedmf.model.primitives import PRIMITIVES, flag_keywords

from .binary_codec import EncodeError, check_index_widths, check_integer_range
from .errors import WriteError
from .refs import plan_references
from .text_codec import format_float, format_scalar
from .text_lex import quote

from .numtext import format_numbers as _format_numbers

LINE_LIMIT = 72
_NAN32 = np.uint32(0x7FC00000)  # the float32 bits the text reader makes of "nan"
_NAN64 = np.uint64(0x7FF8000000000000)
VECTOR_MIN = 256  # below this many numbers, per-number Python formatting is cheaper than a numpy pass


def is_block(piece) -> bool:
    """Multi-line pieces: pre-formatted text ending in a newline, or an ASCII byte array from numtext."""
    return not isinstance(piece, str) or piece.endswith("\n")


def format_block(arr: np.ndarray, kind: str, per_line: int, indent: str):
    """Numbers laid out ``per_line`` to a line, each line indented and ending in a newline.

    Large arrays come back as ASCII bytes (numpy uint8) straight from the
    vectorised formatter; small ones as str.
    """
    flat = np.asarray(arr).reshape(-1)
    if flat.size == 0:
        return ""
    big = flat.size >= VECTOR_MIN
    if kind[0] == "f":
        if kind == "f4" and big:
            return _format_numbers(flat.astype(np.float32), "f32", per_line, indent, "\n", as_bytes=True)
        if kind == "f4":
            # numpy's str of a float32 scalar is its shortest round-trip form; iterating the array is cheap
            strs = [t[:-2] if t.endswith(".0") else t for t in map(str, flat.astype(np.float32))]
        else:
            strs = [format_float(v, kind) for v in flat.astype(np.float64).tolist()]
    else:
        if big:
            return _format_numbers(flat.astype(np.int64), "int", per_line, indent, "\n", as_bytes=True)
        strs = [str(v) for v in flat.astype(np.int64).tolist()]
    lines = [indent + " ".join(strs[i:i + per_line]) + "\n" for i in range(0, len(strs), per_line or len(strs))]
    return "".join(lines)


def hex_block(data: bytes, indent: str) -> str:
    h = data.hex().upper()
    return "".join(f"{indent}0x{h[i:i + 32]}\n" for i in range(0, len(h), 32))


class TextWriter:
    def __init__(self, doc: Document):
        self.doc = doc
        self.plan = plan_references(doc)
        self.out: list[str] = []
        self.findings: list[Finding] = []
        self.written: set[int] = set()
        self.labels: dict[int, str] = {}
        self.counter = 0
        self.last_trimesh: Node | None = None
        self._make_labels()

    def _make_labels(self) -> None:
        taken: set[str] = {"tableofcontents0", "tableofcontents1"}
        for key, node in self.plan.nodes.items():
            label = node.label
            if not label or label in taken or not all(c.isalnum() or c in "_-." for c in label):
                label = None
            if label is None:
                base = "".join(c for c in node.type_name.lower() if c.isalnum()) or "object"
                while True:
                    self.counter += 1
                    label = f"{base}{self.counter}"
                    if label not in taken:
                        break
            taken.add(label)
            self.labels[key] = label

    def write(self) -> list[str]:
        doc = self.doc
        flags = flag_keywords("MetafileFlags", doc.flags) or str(doc.flags)
        self.out.append(f"3DMetafile ( {doc.version[0]} {doc.version[1]} {flags} tableofcontents0> )\n")
        toc_at = self.plan.toc_position
        for i, node in enumerate(doc.roots):
            if i == toc_at:
                self.write_toc()
            self.write_node(node, 0, (ROOT_FMT % i,))
        if toc_at is not None and toc_at >= len(doc.roots):
            self.write_toc()
        if doc.trailing:
            self.findings.append(Finding(WARNING, f"{len(doc.trailing)} trailing bytes after the last object cannot be "
                                                  "represented in text and were not written"))
        return self.out

    # -- objects --------------------------------------------------------------------------
    def write_node(self, node: Node, depth: int, path: tuple) -> None:
        ind = "\t" * depth
        if isinstance(node, Ref):
            target = node.target
            if target is None:
                self.out.append(f"{ind}Reference ( {node.ref_id or 0} )\n")
                return
            if self.doc.is_stream or (id(target) in self.plan.inline_at_ref and id(target) not in self.written):
                self.plan.inline_at_ref.discard(id(target))
                self.write_node(target, depth, path + ("r",))
                return
            self.out.append(f"{ind}Reference ( {self.plan.ids[id(target)]} )\n")
            return
        key = id(node)
        if key in self.plan.ids:
            if key in self.written:
                self.out.append(f"{ind}Reference ( {self.plan.ids[key]} )\n")
                return
            self.out.append(f"{ind}{self.labels[key]}:\n")
        self.written.add(key)
        if node.members is not None:
            outer = ind
            if node.boxed:  # a container's root keeps its container: its end is what ends a group left open
                self.out.append(f"{outer}Container (\n")
                ind, depth = ind + "\t", depth + 1
            self.out.append(f"{ind}BeginGroup (\n")
            self.write_plain(node, depth + 1, path)
            for i, child in enumerate(node.children):
                self.write_node(child, depth + 1, path + (CHILD_FMT % i,))
            self.out.append(f"{ind})\n")
            for i, member in enumerate(node.members):
                self.write_node(member, depth + 1, path + (MEMBER_FMT % i,))
            if node.closed:
                self.out.append(f"{ind}EndGroup ( )\n")
            if node.boxed:
                self.out.append(f"{outer})\n")
            return
        if node.is_container:
            self.out.append(f"{ind}Container (\n")
            self.write_plain(node, depth + 1, path)
            for i, child in enumerate(node.children):
                self.write_node(child, depth + 1, path + (CHILD_FMT % i,))
            self.out.append(f"{ind})\n")
            return
        self.write_plain(node, depth, path)

    def write_plain(self, node: Node, depth: int, path: tuple) -> None:
        ind = "\t" * depth
        if isinstance(node, UnknownNode):
            self.write_unknown(node, ind)
            return
        t = node.type
        layout = choose_layout(t, node.fields, node.layout)
        if layout is None:
            if t.layouts:
                raise WriteError(f"{format_path(path)}: {t.name} values fit none of its layouts")
            self.out.append(f"{ind}{t.name} ( )\n")
            return
        self._check_nans(node, layout, path)
        try:
            pieces = self.format_fields(node, layout, ind + "\t")
        except (KeyError, ValueError, TypeError, EncodeError) as exc:
            raise WriteError(f"{format_path(path)}: {t.name}: {exc}") from None
        if t.name == "TriMesh":
            self.last_trimesh = node
        inline = [p for p in pieces if not is_block(p)]
        if len(inline) == len(pieces) and sum(len(p) + 1 for p in pieces) + len(ind) + len(t.name) < LINE_LIMIT:
            body = " ".join(pieces)
            self.out.append(f"{ind}{t.name} ( {body} )\n" if body else f"{ind}{t.name} ( )\n")
            return
        self.out.append(f"{ind}{t.name} (\n")
        line: list[str] = []
        for p in pieces:
            if is_block(p):
                if line:
                    self.out.append(ind + "\t" + " ".join(line) + "\n")
                    line = []
                self.out.append(p)
            else:
                line.append(p)
        if line:
            self.out.append(ind + "\t" + " ".join(line) + "\n")
        self.out.append(f"{ind})\n")

    def _check_nans(self, node: Node, layout, path: tuple) -> None:
        """Report float fields holding a NaN that text cannot spell (a payload, or a sign): text has only ``nan``."""
        for f in layout.fields:
            kind = f.primitive.scalar
            if kind not in ("f4", "f8", "attrvalues"):
                continue
            value = node.fields.get(f.name)
            if value is None:
                continue
            if not isinstance(value, np.ndarray):
                items = value if isinstance(value, tuple) else (value,)
                if all(x == x for x in items if isinstance(x, float)):
                    continue  # the common case costs one comparison per number
                value = np.asarray(items)
            if value.dtype.kind != "f" or value.size == 0:
                continue
            nans = np.isnan(value)
            if not nans.any():
                continue
            if kind != "f8":
                odd = value.astype(np.float32)[nans].view(np.uint32) != _NAN32
            else:
                odd = value.astype(np.float64)[nans].view(np.uint64) != _NAN64
            if odd.any():
                self.findings.append(Finding(WARNING, f"{format_path(path)}: {node.type_name}.{f.name} holds a NaN payload or "
                                                      "sign that text cannot spell; written as nan", format_path(path)))

    def format_fields(self, node: Node, layout, ind: str) -> list[str]:
        """Inline tokens (no newline) and pre-formatted blocks (ending in a newline)."""
        values = derive_counts(layout, node.fields)
        pieces: list[str] = []
        for f in layout.fields:
            v = values[f.name]
            prim = f.primitive
            kind = prim.scalar
            if not f.is_array:
                pieces.append(format_scalar(v, f))
                continue
            if kind == "raw":
                data = np.asarray(v, np.uint8).tobytes()
                if len(data) != f.count_of(values):
                    raise ValueError(f"{f.name} holds {len(data)} bytes, its count says {f.count_of(values)}")
                if data:
                    pieces.append(hex_block(data, ind))
            elif kind == "ragged":
                pieces.extend(self.format_ragged(f, v, ind))
            elif kind == "attrvalues":
                pieces.extend(self.format_attr_values(node, values, v, ind))
            else:
                arr = np.asarray(v)
                n = f.count_of(values)
                per = prim.components
                if arr.size != n * per:
                    raise ValueError(f"{f.name} holds {arr.size // max(per, 1)} elements, its count says {n}")
                if kind in ("index", "tmedges"):
                    check_index_widths(f, values, arr.reshape(-1, per))
                elif kind[0] in "iu" and arr.size and arr.dtype != np.dtype(kind):
                    check_integer_range(arr, np.dtype(kind))
                pieces.append(format_block(arr, "f4" if kind == "f4" else ("f8" if kind == "f8" else "int"), per, ind))
        return [p for p in pieces if len(p)]

    def format_ragged(self, f: Field, value, ind: str) -> list:
        spec = RAGGED[f.ragged]
        elem = PRIMITIVES[spec.element]
        counts = np.asarray(value.counts, np.int64)
        lengths = np.abs(counts)
        flat = np.asarray(value.values)
        if elem.components > 1 or spec.heads:
            out = []
            off = 0
            vals = flat.reshape(-1, elem.components) if elem.components > 1 else flat
            for i, c in enumerate(counts.tolist()):
                heads = " ".join(str(int(value.heads[h][i])) for h in spec.heads)
                k = abs(c)
                chunk = vals[off:off + k]
                off += k
                if elem.components > 1:
                    out.append(f"{ind}{c}\n")
                    out.append(format_block(chunk, "f4", elem.components, ind))
                else:
                    items = " ".join(str(int(x)) for x in chunk.tolist())
                    out.append(f"{ind}{heads} {c} {items}\n".replace("  ", " "))
            return out
        # Mesh faces: one record per line, formatted in runs of equal length
        out = []
        start = 0
        off = 0
        n = len(counts)
        while start < n:
            L = lengths[start]
            change = np.flatnonzero(lengths[start:] != L)
            stop = start + (int(change[0]) if change.size else n - start)
            k = stop - start
            run_counts = counts[start:stop]
            if L and np.all(run_counts == run_counts[0]):
                # the same count on every line (all triangles): it goes into the line prefix
                out.append(format_block(flat[off:off + k * L], "int", int(L), f"{ind}{int(run_counts[0])} "))
            else:
                block = np.empty((k, 1 + L), np.int64)
                block[:, 0] = run_counts
                block[:, 1:] = flat[off:off + k * L].reshape(k, L)
                out.append(format_block(block, "int", 1 + int(L), ind))
            off += k * int(L)
            start = stop
        return out

    def format_attr_values(self, node: Node, values: dict, v, ind: str) -> str:
        try:
            n, comps, vkind = attribute_array_shape(values["attributeType"], values["positionOfArray"], self.last_trimesh)
        except UnsizedAttributeArray:
            raise ValueError("AttributeArray without a TriMesh before it") from None
        arr = np.asarray(v)
        if arr.size != n * comps:
            raise ValueError(f"AttributeArray holds {arr.size} values, its TriMesh needs {n * comps}")
        parts = [format_block(arr, "f4" if vkind == "f4" else "int", max(comps, 1), ind)]
        if values.get("useArrayFlag"):
            use = np.asarray(values.get("useArray", np.ones(n, np.uint8)))
            parts.append(format_block(use, "int", 16, ind))
        return parts

    def write_unknown(self, node: UnknownNode, ind: str) -> None:
        if node.raw is not None:
            code = node.code if node.code is not None else 0
            order = "LittleEndian" if node.byteorder == "little" else "BigEndian"
            body = hex_block(node.raw, ind + "\t")
            self.out.append(f"{ind}UnknownBinary ( {code} {len(node.raw)} {order}\n{body}{ind})\n")
            return
        name, text = node.name or "", node.text or ""
        if node.layout == "carrier" or not _spelled_back(name):
            # read from a binary UnknownText (its name may be a known type's, its contents anything), or a name
            # the text syntax would read differently (spaces, parentheses, a label): the carrier holds both exactly
            self.out.append(f"{ind}UnknownText ( {quote(name.encode('latin-1'))} {quote(text.encode('latin-1'))} )\n")
            return
        self.out.append(f"{ind}{name} ({text})\n")


    # -- table of contents -------------------------------------------------------------------
    def write_toc(self) -> None:
        plan = self.plan
        entries = plan.toc_entries()
        if not entries or self.doc.is_stream:
            return
        lines = ["tableofcontents0:\n", "TableOfContents (\n", "\ttableofcontents1>\n",
                 f"\t{plan.ref_seed}\n\t{plan.type_seed}\n\t{plan.entry_type}\n\t{16 if plan.entry_type == 1 else 12}\n",
                 f"\t{len(entries)}\n"]
        for ref_id, node in entries:
            lines.append(f"\t{ref_id} {self.labels[id(node)]}>\n")
            if plan.entry_type == 1:
                # a verbatim binary object is written as UnknownBinary; its own type name may be a number
                # ("-1"), which a reader would take for the next entry's refID
                carried = isinstance(node, UnknownNode) and node.raw is not None
                lines.append(f"\t{'UnknownBinary' if carried else node.type_name}\n")
        lines.append(")\n")
        self.out.extend(lines)


def _spelled_back(name: str) -> bool:
    """Whether ``name ( ... )`` reads back as an unknown object of exactly this name."""
    words = name.split()
    return (bool(words) and " ".join(words) == name and not any(c in name for c in '()#"')
            and not (len(words) > 1 and words[0].endswith(":")))


def encode_text(doc: Document) -> tuple[list, list[Finding]]:
    """The file as byte chunks: runs of small str parts joined and encoded, big number blocks as they are."""
    writer = TextWriter(doc)
    chunks: list = []
    pending: list[str] = []
    for part in writer.write():
        if isinstance(part, str):
            pending.append(part)
            continue
        if pending:
            chunks.append("".join(pending).encode("latin-1"))
            pending = []
        chunks.append(part)
    if pending:
        chunks.append("".join(pending).encode("latin-1"))
    return chunks, writer.findings

