"""Binary 3DMF writer.

Objects are emitted into a list of byte chunks while a running offset is kept;
container and group sizes are back-patched when they close, and the header's
TOC pointer is patched at the end (the way MF3D and Quesa do it).  Reference
IDs and the TOC are regenerated from the tree: every node that some
:class:`Ref` points at gets an ID (its old one when still free).
"""
from __future__ import annotations

import struct
from typing import Iterable

import numpy as np

from threedmf.model.catalogue import fourcc, signed32
from threedmf.model.catalogue_data import CATALOGUE, CUSTOM_CODES
from threedmf.model.document import Document
from threedmf.model.findings import WARNING, Finding
from threedmf.model.layouts import choose_layout
from threedmf.model.node import Node, Ref, UnknownNode
from threedmf.model.paths import CHILD_FMT, MEMBER_FMT, ROOT_FMT, format_path

from .errors import WriteError
from .binary_codec import UKTX_CARRIED, Context, EncodeError, Mismatch, decode_layout, encode_layout, fixed_size, pad4, record_dtype
from .refs import RefPlan, plan_references


RUN_MIN = 16
  # objects in a row before the run encoder is worth its set-up


class BinaryWriter:
    def __init__(self, doc: Document, byteorder: str = "big"):
        if byteorder not in ("big", "little"):
            raise ValueError("byteorder must be 'big' or 'little'")
        self.doc = doc
        self.byteorder = byteorder
        self.bo = ">" if byteorder == "big" else "<"
        self.hdr = struct.Struct(self.bo + "II")
        self.chunks: list[bytes | bytearray] = []
        self.pos = 0
        self.findings: list[Finding] = []
        self.plan: RefPlan = plan_references(doc)
        self.offsets: dict[int, int] = {}  # id(node) -> offset of its outermost wrapper
        self.written: set[int] = set()
        self.custom_codes: dict[str, int] = {}
        self._fixed_cache: dict = {}

    def emit(self, data: bytes | bytearray) -> None:
        self.chunks.append(data)
        self.pos += len(data)

    # -- entry point ------------------------------------------------------------
    def write(self) -> list[bytes | bytearray]:
        doc = self.doc
        header = bytearray(self.hdr.pack(fourcc("3DMF"), 16) + struct.pack(self.bo + "HHIQ", doc.version[0], doc.version[1], doc.flags, 0))
        self.emit(header)
        self._declare_custom_types()
        toc_at = self.plan.toc_position
        roots = doc.roots
        if toc_at is not None and toc_at < len(roots):
            self._write_sequence(roots[:toc_at], (), False)
            self._write_toc(header)
            self._write_sequence(roots[toc_at:], (), False, first=toc_at)
        else:
            self._write_sequence(roots, (), False)
            if toc_at is not None:
                self._write_toc(header)
        if doc.trailing:
            self.emit(self._trailing(doc))
        return self.chunks

    def _trailing(self, doc: Document) -> bytes:
        """The bytes after the last object, with their object header in this file's byte order.

        The reader stopped there because the header it found (type 0, or a size past the end of
        the file) ends the objects; a byte-order change converts that header like every other,
        so the junk is not read as objects in the other byte order.
        """
        data = doc.trailing
        if len(data) < 8 or doc.byteorder == self.byteorder or doc.encoding != "binary":
            return data
        return data[3::-1] + data[7:3:-1] + data[8:]

    # -- custom types --------------------------------------------------------------
    def _declare_custom_types(self) -> None:
        """Map custom type names to codes; declare at the top those the tree does not declare itself."""
        declared: dict[str, int] = {}
        for node in self.doc.roots:
            if node.type is not None and node.type.name == "Type" and node.raw is None:
                declared[node.fields["name"].decode("latin-1")] = node.fields["typeID"]
        self.custom_codes.update(declared)
        needed: list[str] = []
        used = set(self.custom_codes.values())
        for node in self.doc.nodes():
            name = None
            if node.type is not None and node.type.custom:
                name = node.type.name
            elif isinstance(node, UnknownNode) and node.raw is not None and node.code is not None and node.code < 0:
                if node.name:
                    name = node.name
                else:
                    used.add(node.code)  # an undeclared custom code kept verbatim: never hand it to another type
            if name and name not in self.custom_codes and name not in needed:
                needed.append(name)
        # the type seed counts down from -1 past the codes in use (conventional codes such as
        # 0xF0656E61 do not move it), so saving what was read reproduces the TOC's typeSeed
        seed = -1
        for name in needed:
            code = CUSTOM_CODES.get(name)
            if code is None or code in used:
                while seed in used:
                    seed -= 1
                code = seed
            used.add(code)
            self.custom_codes[name] = code
            data = name.encode("latin-1") + b"\0"
            body = struct.pack(self.bo + "i", code) + data + b"\0" * (pad4(len(data)) - len(data))
            self.emit(self.hdr.pack(fourcc("type"), len(body)) + body)
        while seed in used:
            seed -= 1
        self.type_seed = seed

    def _code_of(self, node: Node) -> int:
        t = node.type
        if t.custom:
            return self.custom_codes[t.name] & 0xFFFFFFFF
        if node.code is not None and (node.code & 0xFFFFFFFF) in (t.alt_codes + (t.code,)):
            return node.code & 0xFFFFFFFF
        return t.code

    # -- objects ----------------------------------------------------------------------
    def write_node(self, node: Node, path: tuple) -> None:
        if isinstance(node, Ref):
            self._write_ref(node, path)
            return
        key = id(node)
        if key in self.plan.ids and key in self.written and not self.doc.is_stream:
            # a second definition site of a shared object: write it as a reference
            self._emit_simple(fourcc("rfrn"), struct.pack(self.bo + "I", self.plan.ids[key]))
            return
        self.offsets.setdefault(key, self.pos)
        self.written.add(key)
        if node.members is not None:
            if not node.boxed:
                self._write_group(node, path)
                return
            # a group read as a container's root keeps its container: the container's end is what
            # ends a group left open, so without it the group would swallow the objects after it
            head = bytearray(8)
            self.emit(head)
            begin = self.pos
            self._write_group(node, path)
            head[:] = self.hdr.pack(fourcc("cntr"), self.pos - begin)
            return
        if node.is_container:
            head = bytearray(8)  # size back-patched once the children are written
            self.emit(head)
            begin = self.pos
            self._write_plain(node, path)
            for i, child in enumerate(node.children):
                self.write_node(child, path + (CHILD_FMT % i,))
            head[:] = self.hdr.pack(fourcc("cntr"), self.pos - begin)
        else:
            self._write_plain(node, path)

    def _write_sequence(self, nodes: list[Node], scope: tuple, members: bool, first: int = 0) -> None:
        """Top-level objects or group members; long runs of alike plain objects go out in one numpy pass."""
        i = 0
        n = len(nodes)
        while i < n:
            run = self._run_length(nodes, i)
            if run >= RUN_MIN and self._write_run(nodes[i:i + run]):
                i += run
                continue
            index = first + i
            self.write_node(nodes[i], scope + ((MEMBER_FMT if members else ROOT_FMT) % index,))
            i += 1

    def _run_length(self, nodes: list[Node], i: int) -> int:
        head = nodes[i]
        if not self._runnable(head) or i + RUN_MIN > len(nodes):
            return 0
        t, layout, code = head.type, head.layout, head.code
        j = i + 1
        while j < len(nodes):
            node = nodes[j]
            if node.type is not t or node.layout != layout or node.code != code or not self._runnable(node):
                break
            j += 1
        return j - i

    def _runnable(self, node: Node) -> bool:
        """A plain, unshared object of a type whose (full) layout has a fixed size."""
        return (type(node) is Node and not node.children and not node.boxed and node.members is None
                and node.raw is None and id(node) not in self.plan.ids and node.type is not None
                and node.type.layouts and node.layout == node.type.layouts[0].name
                and not node.type.custom and self._fixed(node.type) is not None)

    def _fixed(self, t):
        cached = self._fixed_cache.get(t)
        if cached is None:
            layout = t.layouts[0]
            size = fixed_size(layout)
            cached = self._fixed_cache[t] = (layout, size, record_dtype(layout, self.bo)) if size is not None and layout.when is None \
                else (None, None, None)
        return cached[1]

    def _write_run(self, run: list[Node]) -> bool:
        """Encode a run in one record array; False (nothing written) when some value does not fit."""
        t = run[0].type
        layout, size, dtype = self._fixed_cache[t]
        records = np.empty(len(run), dtype)
        try:
            records["_code"] = self._code_of(run[0])
            records["_size"] = size
            for f in layout.fields:
                values = np.array([node.fields[f.name] for node in run])
                records[f.name] = values
                if records[f.name].dtype.kind in "iu" and not np.array_equal(records[f.name], values):
                    return False  # a value the field cannot hold: the per-object path refuses it by name
        except (KeyError, ValueError, TypeError, OverflowError):
            return False  # the per-object path reports what is wrong
        self.emit(records.view(np.uint8))
        return True

    def _write_ref(self, ref: Ref, path: tuple) -> None:
        target = ref.target
        if target is None:
            self._emit_simple(fourcc("rfrn"), struct.pack(self.bo + "I", ref.ref_id or 0))
            return
        if self.doc.is_stream or (id(target) not in self.written and id(target) in self.plan.inline_at_ref):
            if id(target) in self.plan.inline_at_ref:
                self.plan.inline_at_ref.discard(id(target))
            self.write_node(target, path + ("r",))
            return
        self._emit_simple(fourcc("rfrn"), struct.pack(self.bo + "I", self.plan.ids[id(target)]))

    def _write_group(self, group: Node, path: tuple) -> None:
        head = bytearray(8)
        self.emit(head)
        begin = self.pos
        self._write_plain(group, path)
        for i, child in enumerate(group.children):
            self.write_node(child, path + (CHILD_FMT % i,))
        head[:] = self.hdr.pack(fourcc("bgng"), self.pos - begin)
        self._write_sequence(group.members, path, True)
        if group.closed:
            self._emit_simple(fourcc("endg"), b"")

    def _emit_simple(self, code: int, body: bytes) -> None:
        self.emit(self.hdr.pack(code, len(body)) + body)

    def _write_plain(self, node: Node, path: tuple) -> None:
        """The object itself (no container): header plus data."""
        if isinstance(node, UnknownNode):
            self._write_unknown(node)
            return
        t = node.type
        if node.raw is not None:
            self._emit_simple(self._code_of(node), node.raw)
            return
        layout = choose_layout(t, node.fields, node.layout)
        if layout is None:
            if t.layouts:
                raise WriteError(f"{format_path(path)}: {t.name} values fit none of its layouts")
            self._emit_simple(self._code_of(node), b"")
            return
        parent = self._trimesh_for(node)
        try:
            parts = encode_layout(layout, node.fields, self.bo, parent)
        except EncodeError as exc:
            raise WriteError(f"{format_path(path)}: {t.name}: {exc}") from None
        size = sum(len(p) for p in parts)
        self.emit(self.hdr.pack(self._code_of(node), size))
        for p in parts:
            self.emit(p)
        if t.name == "TriMesh":
            self._last_trimesh = node

    _last_trimesh: Node | None = None  # AttributeArray sizes come from the TriMesh written last

    def _trimesh_for(self, node: Node) -> Node | None:
        return self._last_trimesh if node.type.name == "AttributeArray" else None

    def _write_unknown(self, node: UnknownNode) -> None:
        """A verbatim object, written so that it reads back as the same verbatim object.

        Its own code and bytes are written as they were only when a reader would again keep them
        verbatim: a code no catalogue entry decodes, in the byte order it was read in.  A damaged
        object of a known type (kept because its bytes fit none of its layouts, or because it was
        truncated), a structural code (container, group, reference, type 0...) or bytes of the
        other byte order go into an UnknownBinary carrier, whose exact size and byte-order flag
        keep a save from turning them into a real object.
        """
        if node.raw is not None:
            code = node.code if node.code is not None else 0
            if node.name and code < 0 and node.name in self.custom_codes:
                code = self.custom_codes[node.name]
            if self._verbatim_ok(node, code):
                self._emit_simple(code & 0xFFFFFFFF, node.raw)
            else:
                data = node.raw
                body = struct.pack(self.bo + "iII", code, len(data), 0 if node.byteorder != "little" else 1) + data + \
                    b"\0" * (pad4(len(data)) - len(data))
                self._emit_simple(fourcc("ukbn"), body)
            return
        name = (node.name or "").encode("latin-1")
        text = (node.text or "").encode("latin-1")
        if b"\0" in name or b"\0" in text:
            # a C string cannot hold a NUL: carry both strings with exact lengths in an UnknownBinary of type 'uktx'
            data = UKTX_CARRIED + struct.pack(">I", len(name)) + name + text
            body = struct.pack(self.bo + "iII", signed32(fourcc("uktx")), len(data), 0 if self.byteorder == "big" else 1) + \
                data + b"\0" * (pad4(len(data)) - len(data))
            self._emit_simple(fourcc("ukbn"), body)
            return
        name += b"\0"
        text += b"\0"
        body = name + b"\0" * (pad4(len(name)) - len(name)) + text + b"\0" * (pad4(len(text)) - len(text))
        self._emit_simple(fourcc("uktx"), body)

    def _verbatim_ok(self, node: UnknownNode, code: int) -> bool:
        """Whether ``code`` plus ``node.raw`` re-reads as this same verbatim object (else it needs a carrier)."""
        if node.layout == "carrier" or node.byteorder not in (None, self.byteorder) or code == 0:
            return False
        if code < 0:
            # a custom code: verbatim again when it is undeclared, or declared for this node's own name
            owner = next((n for n, c in self.custom_codes.items() if c == code), None)
            if owner != node.name and not (owner is None and not node.name):
                return False
            t = CATALOGUE.lookup_name(owner) if owner else None
        else:
            t = CATALOGUE.by_code.get(code)
        if t is None:
            return True
        raw = node.raw
        if t.structural:
            if t.name == "Container":
                return not raw  # an empty container is kept as it was; contents would be read as objects
            if t.name == "Reference":
                return len(raw) != 4
            if t.name not in ("Type", "UnknownBinary", "UnknownText"):
                return False  # BeginGroup, EndGroup, TableOfContents: always read as structure
        parent = self._last_trimesh if t.name == "AttributeArray" else None
        if t.name == "AttributeArray" and parent is None:
            return True  # no TriMesh before it: the reader cannot size it, so keeps it verbatim again
        ctx = Context(parent) if parent is not None else None
        for layout in t.layouts:
            try:
                decode_layout(layout, raw, 0, len(raw), self.bo, ctx)
            except (Mismatch, struct.error, ValueError, OverflowError, KeyError):
                continue
            return False  # these bytes now decode (a truncated object whose size the save made exact, say)
        return True

    # -- table of contents ------------------------------------------------------------
    def _write_toc(self, header: bytearray) -> None:
        plan = self.plan
        entries = plan.toc_entries()
        if not entries or self.doc.is_stream:
            return
        # offsets are filled in by finish(): a TOC may precede the objects it lists
        entry_type = plan.entry_type
        esize = 16 if entry_type == 1 else 12
        toc_pos = self.pos
        body = bytearray(struct.pack(self.bo + "QIiIII", 0, plan.ref_seed, min(self.type_seed, plan.type_seed), entry_type, esize,
                                     len(entries)))
        patches = []
        for ref_id, node in entries:
            patches.append((len(body) + 4, node))
            if entry_type == 1:
                body += struct.pack(self.bo + "IQI", ref_id, 0, self._toc_type(node))
            else:
                body += struct.pack(self.bo + "IQ", ref_id, 0)
        self.emit(self.hdr.pack(fourcc("toc "), len(body)))
        self.emit(body)
        self._toc_patch = (body, patches)
        header[16:24] = struct.pack(self.bo + "Q", toc_pos)

    def _toc_type(self, node: Node) -> int:
        if isinstance(node, Ref) or node.type is None:
            return 0
        if node.type.custom:
            return self.custom_codes.get(node.type.name, 0) & 0xFFFFFFFF
        return self._code_of(node)

    def finish(self) -> list[bytes | bytearray]:
        chunks = self.write()
        patch = getattr(self, "_toc_patch", None)
        if patch is not None:
            body, patches = patch
            for at, node in patches:
                off = self.offsets.get(id(node))
                if off is None:
                    self.findings.append(Finding(WARNING, f"referenced {node.type_name} was not written; its TOC entry is empty"))
                    off = 0
                body[at:at + 8] = struct.pack(self.bo + "Q", off)
        return chunks


def encode_binary(doc: Document, byteorder: str = "big") -> tuple[list[bytes | bytearray], list[Finding]]:
    writer = BinaryWriter(doc, byteorder)
    chunks = writer.finish()
    return chunks, writer.findings


def to_bytes(chunks: Iterable[bytes | bytearray]) -> bytes:
    return b"".join(chunks)
