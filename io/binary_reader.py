"""Binary 3DMF reader (format digest §3, §1).

Navigation is by exact sizes only: the next object starts at ``offset + 8 +
size`` (TriMesh and AttributeArray are unpadded, so later objects may be
unaligned).  Every problem that leaves the rest of the file readable becomes a
finding; only a file that is not 3DMF at all raises :class:`ThreeDMFError`.
"""
from __future__ import annotations

import struct

import numpy as np

from threedmf.model.catalogue import code_to_tag, fourcc, signed32
from threedmf.model.catalogue_data import CATALOGUE
from threedmf.model.document import Document, TocInfo
from threedmf.model.layouts import complete_fields
from threedmf.model.findings import ERROR, INFO, WARNING, Finding, Location, ThreeDMFError
from threedmf.model.node import Node, Ref, UnknownNode, make_node
from threedmf.model.paths import format_path
from threedmf.model.validate import validate

from .finding_log import FindingLog
from .groups import GroupSequence
from .refs import link_references
from .binary_codec import UKTX_CARRIED, Context, Mismatch, decode_layout, fixed_size, record_dtype

C_CNTR = fourcc("cntr")
C_BGNG = fourcc("bgng")
C_ENDG = fourcc("endg")
C_RFRN = fourcc("rfrn")
C_TOC = fourcc("toc ")
C_TYPE = fourcc("type")
C_UKBN = fourcc("ukbn")
C_UKTX = fourcc("uktx")
C_ATAR = fourcc("atar")
C_TMSH = fourcc("tmsh")
MAGIC = b"3DMF"
MAGIC_LE = b"FMD3"
MAX_DEPTH = 256


class BinaryReader:
    """Reads one binary metafile held in memory into a :class:`Document`."""

    def __init__(self, data: bytes):
        self.data = data
        self.log = FindingLog()
        self.findings: list[Finding] = self.log.findings
        self.types: dict[int, str] = {}  # custom codes declared by Type objects
        self.by_offset: dict[int, Node] = {}
        self.refs: list[Ref] = []
        self.toc_entries: dict[int, tuple[int, int]] = {}
        self.toc_offsets: set[int] = set()
        self.stop_at: int | None = None
        self.toc_index: int | None = None
        self.run_layouts: dict = {}
        self.stacked: dict[str, list] = {}  # runs decoded as arrays, handed to validation
        self.by_type: dict[str, list[Node]] = {}  # decoded nodes by type name, handed to validation
        self.toc_targets: set[int] = set()
        self.last_trimesh: Node | None = None  # AttributeArray sizes come from "the TriMesh most recently read"
        self.progress = None  # (bytes done, total) -> None, called while reading top-level objects

    # -- diagnostics -------------------------------------------------------
    def note(self, severity: str, message: str, offset: int | None, path: tuple = ()) -> None:
        self.log.note(severity, message, format_path(path), lambda: Location(offset=offset))

    # -- entry point -------------------------------------------------------
    def read(self) -> Document:
        data = self.data
        if len(data) < 8 or data[:4] not in (MAGIC, MAGIC_LE):
            raise ThreeDMFError("not a binary 3DMF file (missing '3DMF' header)", Location(offset=0))
        self.bo = bo = ">" if data[:4] == MAGIC else "<"
        self.hdr = struct.Struct(bo + "II")
        size = self.hdr.unpack_from(data, 0)[1]
        if len(data) < 24:
            raise ThreeDMFError(f"file ends inside the metafile header ({len(data)} of 24 bytes)", Location(offset=len(data)))
        major, minor, flags, toc_location = struct.unpack_from(bo + "HHIQ", data, 8)
        if size != 16:
            self.note(WARNING, f"metafile header size is {size}, expected 16", 4)
        doc = Document(version=(major, minor), flags=flags, encoding="binary", byteorder="big" if bo == ">" else "little")
        if flags > 3:
            self.note(WARNING, f"unknown metafile flags {flags:#x}", 12)
        if major != 1:
            self.note(WARNING, f"unsupported metafile version {major}.{minor}", 8)
        if toc_location:
            doc.toc = self._read_toc_chain(toc_location)
            self.toc_targets = {off for off, _ in self.toc_entries.values()}
        roots, end = self._read_sequence(24, len(data), 0, ())
        doc.roots = roots
        if doc.toc is not None:
            doc.toc.position = len(roots) if self.toc_index is None else self.toc_index
        if end < len(data):
            doc.trailing = bytes(data[end:])
            if self.stop_at is None:
                self.note(WARNING, f"{len(data) - end} bytes after the last object (kept as trailing data)", end)
        self._resolve_refs(doc)
        for path, node, severity, message in validate(doc, stacked=self.stacked, by_type=self.by_type):
            self.note(severity, message, node.loc, path)
        doc.findings = self.log.finish()
        return doc

    # -- TOC ----------------------------------------------------------------
    def _read_toc_chain(self, location: int) -> TocInfo | None:
        info = TocInfo()
        seen = set()
        chain = 0
        data = self.data
        while location:
            if location in seen:
                self.note(WARNING, "table of contents chain loops; stopped following it", location)
                break
            seen.add(location)
            if location + 36 > len(data):
                self.note(WARNING, f"table of contents offset {location} is outside the file; references stay unresolved", 16)
                return info if chain else None
            code, size = self.hdr.unpack_from(data, location)
            if code != C_TOC:
                self.note(WARNING, f"no table of contents at offset {location} (found {code_to_tag(code)!r}); references stay unresolved",
                          location)
                return info if chain else None
            next_toc, ref_seed, type_seed, entry_type, entry_size, n = struct.unpack_from(self.bo + "QIiIII", data, location + 8)
            want = {0: 12, 1: 16}.get(entry_type)
            if want is None or entry_size != want or size != 28 + n * entry_size or location + 8 + size > len(data):
                self.note(WARNING, f"malformed table of contents at offset {location} (entry type {entry_type}, entry size "
                                   f"{entry_size}, {n} entries, size {size}); references stay unresolved", location)
                return info if chain else None
            chain += 1
            self.toc_offsets.add(location)
            info.entry_type = entry_type
            info.ref_seed = ref_seed if info.ref_seed is None else max(info.ref_seed, ref_seed)
            info.type_seed = min(info.type_seed, type_seed) if chain > 1 else type_seed
            entry = struct.Struct(self.bo + ("IQI" if entry_type == 1 else "IQ"))
            pos = location + 36
            for _ in range(n):
                fields = entry.unpack_from(data, pos)
                self.toc_entries[fields[0]] = (fields[1], fields[2] if entry_type == 1 else 0)
                pos += entry_size
            location = next_toc
        info.chained = chain
        return info

    # -- object sequences ----------------------------------------------------
    def _read_sequence(self, pos: int, end: int, depth: int, path: tuple) -> tuple[list[Node], int]:
        """Objects in ``[pos, end)``, folding BeginGroup ... EndGroup into group nodes."""
        data = self.data
        hdr = self.hdr
        seq = GroupSequence(path, depth == 0, self.note)
        progress = self.progress if depth == 0 else None
        step = max(len(data) // 200, 1 << 16)  # report every half per cent of the file (or 64 KiB)
        reported = pos
        while end - pos >= 8:
            if progress is not None and pos - reported >= step:
                reported = pos
                progress(pos, len(data))
            code, size = hdr.unpack_from(data, pos)
            if code == 0 and depth == 0:
                self.note(WARNING, f"type code 0 found: treated as the end of the objects; the {len(data) - pos} bytes from "
                                   "here on are kept as trailing data", pos)
                self.stop_at = pos
                break
            body = pos + 8
            obj_end = body + size
            if obj_end > end:
                where = "file" if depth == 0 else "enclosing container"
                self.note(ERROR, f"object {code_to_tag(code)!r} claims {size} bytes but the {where} has only {end - body} left",
                          pos, path)
                if depth == 0:
                    self.stop_at = pos
                    break
                scode = signed32(code)
                node = UnknownNode(code=scode, name=self.types.get(scode) if scode < 0 else None, raw=bytes(data[body:end]),
                                   byteorder=self._order, loc=pos)
                node.layout = "truncated"
                seq.add(node)
                pos = end
                break
            if code == C_ENDG:
                here = seq.next_path()
                if seq.end(pos, data[body:obj_end], self._order) and size:
                    self.note(WARNING, f"EndGroup with {size} data bytes (ignored)", pos, here)
            elif code == C_TOC and depth == 0 and pos in self.toc_offsets:
                if self.toc_index is None and not seq.open_groups:
                    self.toc_index = len(seq.roots)  # regenerated on save, at the same place
            elif code == C_BGNG:
                seq.begin(self._read_begin_group(pos, body, obj_end, depth, seq.next_path()), pos)
            else:
                run = self._run_layout(code, size)
                if run is not None:
                    nodes = self._read_run(run, code, size, pos, end)
                    if nodes:
                        seq.extend(nodes)
                        pos += len(nodes) * (8 + size)
                        continue
                seq.add(self._read_object(code, pos, body, obj_end, depth, seq.next_path()))
            pos = obj_end
        return seq.finish(), pos

    # -- runs of identical fixed-size objects ------------------------------------
    def _run_layout(self, code: int, size: int):
        """The layout every object with this code and size decodes with, when that is certain without reading it."""
        key = (code, size)
        cached = self.run_layouts.get(key, False)
        if cached is not False:
            return cached
        result = None
        t = CATALOGUE.by_code.get(code)
        if t is not None and not t.custom and code not in (C_TYPE, C_ATAR, C_UKBN, C_UKTX, C_RFRN, C_CNTR, C_TOC):
            for layout in t.layouts:
                fixed = fixed_size(layout)
                if fixed is None:
                    break  # a variable layout comes first: only a real decode can tell
                if fixed == size:
                    if layout.when is None:
                        result = (t, layout, record_dtype(layout, self.bo))
                    break
        self.run_layouts[key] = result
        return result

    def _read_run(self, run, code: int, size: int, pos: int, end: int) -> list[Node]:
        """Decode a run of objects with identical headers in one numpy pass (100k Triangles in a row)."""
        stride = 8 + size
        available = (end - pos) // stride
        if available < 16:
            return []
        data = self.data
        head = data[pos:pos + 8]
        last = pos + 15 * stride
        if data[pos + stride:pos + stride + 8] != head or data[last:last + 8] != head:
            return []  # no run of 16 here: a cheap look before numpy's set-up (alternating objects cost 2x without it)
        heads = np.frombuffer(self.data, np.dtype([("c", self.bo + "u4"), ("s", self.bo + "u4"), ("b", f"V{size}")]),
                              available, pos)
        n = 0
        chunk = 64
        while n < available:
            part = heads[n:n + chunk]
            ok = (part["c"] == code) & (part["s"] == size)
            if not ok.all():
                n += int(np.argmin(ok))
                break
            n += len(part)
            chunk *= 4
        if n < 16:
            return []
        t, layout, dtype = run
        records = np.frombuffer(self.data, dtype, n, pos)
        columns = []
        for f in layout.fields:
            col = records[f.name]
            if f.is_array:
                columns.append(col)  # per-object views into the file buffer
            elif f.primitive.components > 1:
                columns.append([tuple(v) for v in col.tolist()])
            else:
                columns.append(col.tolist())
        names = layout.field_names
        name = layout.name
        complete = layout is not t.layouts[0]
        nodes: list[Node] = []
        append = nodes.append
        new = object.__new__
        locs = range(pos, pos + n * stride, stride)
        if len(columns) == 1 and not complete:
            only = names[0]
            rows = zip(locs, columns[0])
            for loc, value in rows:  # the hot loop: 100k Triangles in a row are common
                node = new(Node)
                node.type = t
                node.fields = {only: value}
                node.children = []
                node.layout = name
                node.loc = loc
                append(node)
        else:
            for loc, values in zip(locs, zip(*columns) if columns else ((),) * n):
                fields = dict(zip(names, values))
                append(make_node(t, complete_fields(t, layout, fields) if complete else fields, name, loc))
        if t.category == "group":
            for node in nodes:
                node.members = []
        if code != t.code:  # an alternative code ('ornt', 'lida') is kept, as _decode does, so a save reproduces it
            for node in nodes:
                node.code = signed32(code)
        self.by_type.setdefault(t.name, []).extend(nodes)
        self.stacked.setdefault(t.name, []).append((nodes, {f.name: records[f.name] for f in layout.fields if f.is_array}))
        if self.toc_targets:
            for i in range(n):
                off = pos + i * stride
                if off in self.toc_targets:
                    self.by_offset[off] = nodes[i]
        return nodes

    @property
    def _order(self) -> str:
        return "big" if self.bo == ">" else "little"

    def _read_begin_group(self, pos: int, body: int, end: int, depth: int, path: tuple) -> Node:
        if depth >= MAX_DEPTH or len(path) > MAX_DEPTH:  # path: also counts groups left open (BeginGroup without EndGroup)
            raise ThreeDMFError("objects nested too deeply", Location(offset=pos))
        inner, _ = self._read_sequence(body, end, depth + 1, path)
        if not inner or inner[0].members is None:
            self.note(WARNING, "BeginGroup does not start with a group object; read as a plain Group", pos, path)
            group = Node(CATALOGUE["Group"], {}, inner, [], loc=pos)
        else:
            group = inner[0]
            group.children.extend(inner[1:])
            group.loc = pos
        self.by_offset[pos] = group
        return group

    def _read_object(self, code: int, pos: int, body: int, end: int, depth: int, path: tuple) -> Node:
        data = self.data
        if code == C_CNTR:
            if depth >= MAX_DEPTH:
                raise ThreeDMFError("containers nested too deeply", Location(offset=pos))
            inner, _ = self._read_sequence(body, end, depth + 1, path)
            if not inner:
                self.note(WARNING, "empty Container (kept)", pos, path)
                node = UnknownNode(code=C_CNTR, raw=b"", byteorder=self._order, loc=pos)
            else:
                node = inner[0]
                node.children.extend(inner[1:])
                node.boxed = True
                node.loc = pos
            self.by_offset[pos] = node
            return node
        if code == C_RFRN:
            if end - body != 4:
                self.note(WARNING, f"Reference of size {end - body} (kept verbatim)", pos, path)
                return UnknownNode(code=code, raw=bytes(data[body:end]), byteorder=self._order, loc=pos)
            ref = Ref(None, struct.unpack_from(self.bo + "I", data, body)[0], loc=pos)
            self.refs.append(ref)
            return ref
        scode = signed32(code)
        t = CATALOGUE.by_code.get(code)
        name = None
        if t is None and scode < 0:
            name = self.types.get(scode)
            if name is not None:
                t = CATALOGUE.lookup_name(name)
                if t is not None and not t.custom:
                    t = None
        if code == C_TOC:  # a TableOfContents where the header's chain does not lead: structure, not an object
            self.note(WARNING, "TableOfContents outside the header's chain kept verbatim", pos, path)
            node = UnknownNode(code=code, raw=bytes(data[body:end]), byteorder=self._order, loc=pos)
            self.by_offset[pos] = node
            return node
        if code in (C_UKBN, C_UKTX):
            carrier = self._read_unknown_binary_carrier if code == C_UKBN else self._read_unknown_text_carrier
            node = carrier(pos, body, end, path)
            self.by_offset[pos] = node  # a carried unknown object may be the target of a Reference too
            return node
        if t is None:
            if scode >= 0:
                self.note(INFO, f"unknown object type {code_to_tag(code)!r} ({end - body} bytes) kept verbatim", pos, path)
            elif name is None:
                self.note(INFO, f"custom object type {scode} used without a Type declaration; kept verbatim", pos, path)
            node = UnknownNode(code=scode, name=name, raw=bytes(data[body:end]), byteorder=self._order, loc=pos)
            self.by_offset[pos] = node
            return node
        parent = self.last_trimesh if code == C_ATAR else None
        node = self._decode(t, code, pos, body, end, path, parent)
        if code == C_TMSH and node.raw is None:
            self.last_trimesh = node
        if code == C_TYPE and node.raw is None:
            type_id = node.fields["typeID"]
            self.types[type_id] = node.fields["name"].decode("latin-1")
            if type_id >= 0:
                self.note(WARNING, f"Type object declares non-negative code {type_id}", pos, path)
        self.by_offset[pos] = node
        return node

    def _decode(self, t, code: int, pos: int, body: int, end: int, path: tuple, parent) -> Node:
        ctx = Context(parent) if parent is not None else None
        for layout in t.layouts:
            try:
                values = decode_layout(layout, self.data, body, end, self.bo, ctx)
            except (Mismatch, struct.error, ValueError, OverflowError, KeyError):
                continue
            if layout is not t.layouts[0]:
                values = complete_fields(t, layout, values)
            node = make_node(t, values, layout.name, pos)
            self.by_type.setdefault(t.name, []).append(node)
            if code != t.code or t.custom:
                node.code = signed32(code)
            return node
        if t.layouts:
            if t.name == "AttributeArray" and parent is None:
                reason = "no TriMesh before it"
            else:
                reason = f"its {end - body} data bytes fit none of its layouts"
            self.note(WARNING, f"{t.name} could not be decoded ({reason}); kept verbatim", pos, path)
        return UnknownNode(code=signed32(code), name=t.name if t.custom else None, raw=bytes(self.data[body:end]),
                           byteorder=self._order, loc=pos)

    def _read_unknown_binary_carrier(self, pos: int, body: int, end: int, path: tuple) -> Node:
        t = CATALOGUE["UnknownBinary"]
        try:
            values = decode_layout(t.layouts[0], self.data, body, end, self.bo)
        except (Mismatch, struct.error, ValueError):
            self.note(WARNING, "malformed UnknownBinary object kept verbatim", pos, path)
            return UnknownNode(code=C_UKBN, raw=bytes(self.data[body:end]), byteorder=self._order, loc=pos)
        code = values["objectType"]
        raw = values["objectData"].tobytes()
        if code == signed32(C_UKTX):
            spelled = _unknown_text_spelling(raw)
            if spelled is not None:  # an unknown text object whose name or contents hold a NUL (see the writer)
                node = UnknownNode(name=spelled[0], text=spelled[1], loc=pos)
                node.layout = "carrier"
                return node
        node = UnknownNode(code=code, name=self.types.get(code), raw=raw,
                           byteorder="little" if values["byteOrder"] == 1 else "big", loc=pos)
        node.layout = "carrier"
        return node

    def _read_unknown_text_carrier(self, pos: int, body: int, end: int, path: tuple) -> Node:
        t = CATALOGUE["UnknownText"]
        try:
            values = decode_layout(t.layouts[0], self.data, body, end, self.bo)
        except (Mismatch, struct.error, ValueError):
            self.note(WARNING, "malformed UnknownText object kept verbatim", pos, path)
            return UnknownNode(code=C_UKTX, raw=bytes(self.data[body:end]), byteorder=self._order, loc=pos)
        node = UnknownNode(name=values["typeName"].decode("latin-1"), text=values["contents"].decode("latin-1"), loc=pos)
        node.layout = "carrier"
        return node

    # -- references ------------------------------------------------------------
    def _resolve_refs(self, doc: Document) -> None:
        entries: dict[int, Node | str] = {}
        for ref_id, (offset, _type) in self.toc_entries.items():
            target = self.by_offset.get(offset)
            entries[ref_id] = target if target is not None else f"points at offset {offset}, where no object starts"
        link_references(entries, self.refs, self.note)


def _unknown_text_spelling(raw: bytes) -> tuple[str, str] | None:
    """(name, contents) of an unknown text object carried with exact string lengths (see the writer), or None."""
    head = len(UKTX_CARRIED)
    if not raw.startswith(UKTX_CARRIED) or len(raw) < head + 4:
        return None
    n = struct.unpack_from(">I", raw, head)[0]
    if n > len(raw) - head - 4:
        return None
    return raw[head + 4:head + 4 + n].decode("latin-1"), raw[head + 4 + n:].decode("latin-1")


def read_binary(data: bytes, progress=None) -> Document:
    """``progress(bytes_done, total)`` is called every few hundred top-level objects; it may raise to stop."""
    reader = BinaryReader(data)
    reader.progress = progress
    return reader.read()
