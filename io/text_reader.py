"""Text 3DMF reader, tolerant in the ways of the checklist in §2.10 of the format digest.

Structure is read with a small recursive-descent parser: an object is an
optional label, a type name (everything up to ``(``; custom names contain
spaces, commas and colons), then its data.  Containers and BeginGroup hold
objects; every other known type is a leaf whose data span is decoded with the
catalogue.  Unknown names are kept with their source text.  Anything that
leaves the rest of the file readable is a finding with line:column.
"""
from __future__ import annotations

import re
from typing import Callable

from threedmf.model.catalogue_data import CATALOGUE
from threedmf.model.document import Document, TocInfo
from threedmf.model.findings import ERROR, INFO, WARNING, Finding, Location, ThreeDMFError
from threedmf.model.node import Node, Ref, UnknownNode, make_node
from threedmf.model.paths import format_path
from threedmf.model.validate import validate
from threedmf.model.primitives import ENUM_LOOKUP

from .finding_log import FindingLog
from .groups import GroupSequence
from .refs import link_references
from .text_codec import decode_layout_text
from .text_lex import LEAF_STOP_RE, NAME_CHUNK_RE, SKIP_RE, BadNumber, LineMap, Mismatch, Tok, Values, token_number
from .text_runs import Run, RunReader, completer

MAX_DEPTH = 256
try:  # a run of stray ')': possessive (Python 3.11+), so no backtracking state is kept per character
    _CLOSE_RUN_RE = re.compile(r"\)(?:[\s,]*+\))*+")
except re.error:  # pragma: no cover - Python 3.10: one at a time
    _CLOSE_RUN_RE = re.compile(r"\)")


class _EndOfSequence(Exception):
    pass


def _as_is(fields: dict) -> dict:
    return fields


class TextReader:
    progress = None  # (characters done, total) -> None, called while reading top-level objects

    def __init__(self, data: bytes):
        self.data = data
        self.text = data.decode("latin-1")
        self.n = len(self.text)
        self.pos = 0
        self.lines = LineMap(data)
        self.log = FindingLog()
        self.findings: list[Finding] = self.log.findings
        self.labels: dict[str, Node] = {}
        self.refs: list[Ref] = []
        self.toc_entries: dict[int, str] = {}
        self.toc_label: str | None = None
        self.toc_seen: list[tuple[str | None, TocInfo]] = []
        self.last_trimesh: Node | None = None
        self.types: dict[int, str] = {}  # custom codes declared by Type objects (for UnknownBinary carriers)
        self.depth = 0
        self.runs = RunReader(data, self.text)
        self.stacked: dict[str, list] = {}  # runs decoded as arrays, handed to validation
        self._completers: dict[int, Callable[[dict], dict]] = {}  # id(layout) -> what gives its fields the full layout's (defaults made once)

    # -- diagnostics ---------------------------------------------------------------
    def loc(self, offset: int) -> Location:
        line, col = self.lines.locate(offset)
        return Location(offset=offset, line=line, column=col)

    def note(self, severity: str, message: str, offset: int, path: tuple = ()) -> None:
        self.log.note(severity, message, format_path(path), lambda: self.loc(offset))

    def fail(self, message: str, offset: int) -> ThreeDMFError:
        return ThreeDMFError(message, self.loc(offset))

    # -- lexical helpers ---------------------------------------------------------------
    def skip(self) -> None:
        self.pos = SKIP_RE.match(self.text, self.pos).end()

    def read_head(self) -> tuple[str | None, str, int] | None:
        """Label and type name of the next object, leaving pos after its ``(``; None at ``)`` or end."""
        self.skip()
        if self.pos >= self.n or self.text[self.pos] == ")":
            return None
        start = self.pos
        parts = []
        text = self.text
        while True:
            m = NAME_CHUNK_RE.match(text, self.pos)
            parts.append(m.group())
            self.pos = m.end()
            if self.pos >= self.n:
                raise _EndOfSequence(start)
            ch = text[self.pos]
            if ch == "#":
                self.pos = SKIP_RE.match(text, self.pos).end()
                parts.append(" ")
                continue
            if ch == "(":
                self.pos += 1
                break
            raise _EndOfSequence(start)  # ')' or '"' where a name was expected
        words = " ".join(parts).split()
        label = None
        while len(words) > 1 and words[0].endswith(":"):
            label = words[0][:-1]
            words = words[1:]
        name = " ".join(words)
        return label, name, start

    def leaf_end(self, start: int) -> int:
        """Offset of the ``)`` that closes a leaf object whose data starts at ``start``."""
        text = self.text
        data = self.data
        close = data.find(b")", start)
        if close < 0:
            raise self.fail("end of file inside an object (missing ')')", start)
        if data.find(b'"', start, close) < 0 and data.find(b"#", start, close) < 0 and data.find(b"(", start, close) < 0:
            return close
        found = self._matching_close(start)
        if found is None:
            raise self.fail("end of file inside an object (missing ')')", start)
        return found

    def _matching_close(self, at: int) -> int | None:
        """Offset of the ``)`` closing the scope that ``at`` is in, skipping strings, comments and nested pairs."""
        depth = 0
        for m in LEAF_STOP_RE.finditer(self.text, at):
            tok = m.group()
            if tok == "(":
                depth += 1
            elif tok == ")":
                if depth == 0:
                    return m.start()
                depth -= 1
        return None

    # -- entry point ------------------------------------------------------------------
    def read(self) -> Document:
        self.skip()
        head_pos = self.pos
        try:
            head = self.read_head()
        except _EndOfSequence:
            head = None
        if head is None or head[1].lower() != "3dmetafile":
            raise self.fail("not a text 3DMF file (expected '3DMetafile ( major minor flags tocLabel> )')", head_pos)
        end = self.leaf_end(self.pos)
        doc = Document(encoding="text", byteorder="big")
        try:
            values = Values.from_span(self.data, self.text, self.pos, end)
            major = int(values.next_number())
            minor = int(values.next_number())
            flags = 0
            tok = values.next()
            while True:
                if isinstance(tok, Tok):
                    if tok != "|":
                        v = ENUM_LOOKUP["MetafileFlags"].get(tok.lower())
                        flags |= v if v is not None else int(token_number(tok))
                else:
                    flags |= int(tok)
                nxt = values.peek()
                if nxt == "|" or tok == "|":
                    tok = values.next()
                    continue
                break
            toc = values.next() if not values.at_end() else None
        except (Mismatch, BadNumber, ValueError, OverflowError):  # junk, nan or inf where a number belongs
            raise self.fail("malformed 3DMetafile header", head_pos) from None
        if not (0 <= major <= 0xFFFF and 0 <= minor <= 0xFFFF and 0 <= flags <= 0xFFFFFFFF):
            # the binary header holds Uns16 versions and Uns32 flags: a larger number is damage, not a version
            raise self.fail(f"malformed 3DMetafile header (version {major}.{minor}, flags {flags} out of range)", head_pos)
        doc.version = (major, minor)
        doc.flags = flags
        if isinstance(toc, Tok) and toc.endswith(">"):
            self.toc_label = toc[:-1]
        self.pos = end + 1
        self.stream = bool(flags & 1)
        roots = self.read_sequence(top=True, path=())
        doc.roots = roots
        self.finish(doc)
        for path, node, severity, message in validate(doc, stacked=self.stacked):
            self.note(severity, message, node.loc if node.loc is not None else 0, path)
        doc.findings = self.log.finish()
        return doc

    # -- sequences -------------------------------------------------------------------------
    def read_sequence(self, top: bool, path: tuple, opened_at: int | None = None, outer_open: int = 0) -> list[Node]:
        """Objects up to the closing ``)`` (or the end of the file, at top level).

        ``outer_open`` counts groups still open in enclosing scopes: an EndGroup
        met inside a container that opened no group of its own means the
        container lacks its ``)`` (a real Quesa sample does this), so the
        container is closed there and the EndGroup left for the group.
        """
        seq = GroupSequence(path, top, self.note)
        progress = self.progress if top else None
        step = max(self.n // 200, 1 << 16)  # report every half per cent of the file (or 64 KiB)
        reported = self.pos
        while True:
            if progress is not None and self.pos - reported >= step:
                reported = self.pos
                progress(self.pos, self.n)
            try:
                head = self.read_head()
            except _EndOfSequence as stop:
                at = stop.args[0]
                self.note(ERROR, f"unexpected text {self.text[at:at + 20].split()[0]!r} where an object was expected; "
                                 "the rest of this scope is skipped", at, path)
                self.pos = self._skip_to_close(at) if not top else self.n
                break
            if head is None:
                if self.pos >= self.n:
                    if not top:
                        self.note(ERROR, "Container not closed before the end of the file (closed here)",
                                  opened_at if opened_at is not None else self.n, path)
                    break
                # ')' closes this scope
                if top:
                    run = _CLOSE_RUN_RE.match(self.text, self.pos).end()  # a run of them is one finding
                    count = self.text.count(")", self.pos, run)
                    self.note(WARNING, "unmatched ')' at top level (ignored)" if count == 1 else
                              f"{count} unmatched ')' at top level (ignored)", self.pos, path)
                    self.pos = run
                    continue
                self.pos += 1
                break
            label, name, start = head
            key = name.lower()
            if key == "endgroup" and seq.end_closes_scope(outer_open):
                self.note(ERROR, "Container not closed before EndGroup (missing ')'; closed here)", start, path)
                self.pos = start
                break
            if key == "endgroup":
                self.pos = self.leaf_end(self.pos) + 1
                seq.end(start)
                continue
            here = seq.next_path()
            if key == "tableofcontents":
                self.read_toc(label, start, here, top, len(seq.roots))
                continue
            if key == "begingroup":
                group = self.read_begin_group(start, here, outer_open + seq.open_groups)
                self._label(group, label, start)
                seq.begin(group, start)
                continue
            run = self.runs.read(name, start)
            if run is not None:
                self._place_run(run, seq, outer_open + seq.open_groups)
                continue
            node = self.read_object(name, key, start, here, outer_open + seq.open_groups)
            self._label(node, label, start)
            seq.add(node)
        return seq.finish()

    def _place_run(self, run: Run, seq: GroupSequence, open_groups: int) -> None:
        """Place a run's objects; those it could not decode are read one by one, as without runs."""
        labels = run.labels
        if not labels and None not in run.nodes:
            seq.extend(run.nodes)
        else:
            for i, node in enumerate(run.nodes):
                if node is None:
                    body = run.bodies[i]
                    name = self.text[run.names[i]:body - 1].rstrip()  # as spelled (only blanks lie between it and '(')
                    self.pos = body
                    node = self.read_object(name, name.lower(), run.locs[i], seq.next_path(), open_groups)
                label = labels.get(i)
                if label is not None:
                    self._label(node, label, run.locs[i])
                seq.add(node)
        for nodes, arrays in run.stacked:
            self.stacked.setdefault(nodes[0].type.name, []).append((nodes, arrays))
        self.pos = run.end

    def _skip_to_close(self, at: int) -> int:
        """Just past the ``)`` closing the scope at ``at``, or the end of the file."""
        found = self._matching_close(at)
        return self.n if found is None else found + 1

    def _label(self, node: Node, label: str | None, start: int) -> None:
        if label:
            node.label = label
            if label in self.labels:
                self.note(INFO, f"label {label!r} defined twice; the later one wins", start)
            self.labels[label] = node

    # -- objects --------------------------------------------------------------------------------
    def read_object(self, name: str, key: str, start: int, path: tuple, open_groups: int) -> Node:
        if key == "container":
            return self.read_container(start, path, open_groups)
        if key == "reference":
            end = self.leaf_end(self.pos)
            body = self.pos
            self.pos = end + 1
            try:
                values = Values.from_span(self.data, self.text, body, end)
                ref_id = int(values.next_number())
                if not values.at_end() or not 0 <= ref_id <= 0xFFFFFFFF:
                    raise Mismatch  # an ID the binary Uns32 cannot hold is damage, kept verbatim
            except (Mismatch, BadNumber, ValueError, OverflowError):
                self.note(WARNING, "malformed Reference (kept verbatim)", start, path)
                return UnknownNode(name=name, text=self.text[body:end], loc=start)
            ref = Ref(None, ref_id, loc=start)
            self.refs.append(ref)
            return ref
        if key == "3dmetafile":
            self.note(WARNING, "a second 3DMetafile header inside the file (kept verbatim)", start, path)
        t = CATALOGUE.lookup_name(name)
        body = self.pos
        if t is None or t.structural:
            found = self._matching_close(body)
            if found is None:  # as for a known leaf: nothing tells where the object would have ended
                raise self.fail("end of file inside an object (missing ')')", start)
            end = found
            self.pos = end + 1
            self.note(INFO, f"unknown object type {name!r} kept verbatim", start, path)
            return UnknownNode(name=name, text=self.text[body:end], loc=start)
        end = self.leaf_end(body)
        self.pos = end + 1
        try:
            values = Values.from_span(self.data, self.text, body, end)
        except BadNumber as exc:
            self.note(WARNING, f"bad number {exc.token!r} in {t.name} (object kept verbatim)", exc.pos, path)
            return UnknownNode(name=name, text=self.text[body:end], loc=start)
        if t.name == "UnknownBinary":
            return self.read_unknown_binary(values, name, body, end, start, path)
        if t.name == "UnknownText":
            return self.read_unknown_text(values, name, body, end, start, path)
        parent = self.last_trimesh if t.name == "AttributeArray" else None
        node = self.decode(t, values, parent, name, body, end, start, path)
        if t.name == "TriMesh" and node.type is t:
            self.last_trimesh = node
        elif t.name == "Type" and node.type is t:
            self.types[node.fields["typeID"]] = node.fields["name"].decode("latin-1")
        return node

    def decode(self, t, values: Values, parent, name: str, body: int, end: int, start: int, path: tuple) -> Node:
        for layout in t.layouts:
            mark = values.mark()
            try:
                fields = decode_layout_text(layout, values, parent)
            except (Mismatch, ValueError, KeyError, OverflowError):
                values.reset(mark)
                continue
            complete = self._completers.get(id(layout))  # by identity: equal layouts of two types differ in defaults
            if complete is None:
                complete = self._completers[id(layout)] = completer(t, layout) or _as_is
            return make_node(t, complete(fields), layout.name, start)
        if not t.layouts:
            return UnknownNode(name=t.name, text=self.text[body:end], loc=start)
        reason = "no TriMesh before it" if t.name == "AttributeArray" and parent is None else "its values fit none of its layouts"
        at = values.position() or start
        self.note(WARNING, f"{t.name} could not be decoded ({reason}); kept verbatim", at if at > start else start, path)
        return UnknownNode(name=name, text=self.text[body:end], loc=start)

    def read_unknown_binary(self, values: Values, name: str, body: int, end: int, start: int, path: tuple) -> Node:
        t = CATALOGUE["UnknownBinary"]
        try:
            fields = decode_layout_text(t.layouts[0], values)
        except (Mismatch, ValueError):
            self.note(WARNING, "malformed UnknownBinary object kept verbatim", start, path)
            return UnknownNode(name=name, text=self.text[body:end], loc=start)
        code = fields["objectType"]
        node = UnknownNode(code=code, name=self.types.get(code), raw=fields["objectData"].tobytes(),
                           byteorder="little" if fields["byteOrder"] == 1 else "big", loc=start)
        return node

    def read_unknown_text(self, values: Values, name: str, body: int, end: int, start: int, path: tuple) -> Node:
        t = CATALOGUE["UnknownText"]
        try:
            fields = decode_layout_text(t.layouts[0], values)
        except (Mismatch, ValueError):
            self.note(WARNING, "malformed UnknownText object kept verbatim", start, path)
            return UnknownNode(name=name, text=self.text[body:end], loc=start)
        node = UnknownNode(name=fields["typeName"].decode("latin-1"), text=fields["contents"].decode("latin-1"), loc=start)
        node.layout = "carrier"  # its name may be a known type's: a save keeps it in a carrier
        return node

    def read_container(self, start: int, path: tuple, open_groups: int = 0) -> Node:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise self.fail("containers nested too deeply", start)
        inner = self.read_sequence(top=False, path=path, opened_at=start, outer_open=open_groups)
        self.depth -= 1
        if not inner:
            self.note(WARNING, "empty Container (kept)", start, path)
            return UnknownNode(name="Container", text="", loc=start)
        root = inner[0]
        root.children.extend(inner[1:])
        root.boxed = True
        root.loc = start
        return root

    def read_begin_group(self, start: int, path: tuple, open_groups: int = 0) -> Node:
        self.depth += 1
        if self.depth > MAX_DEPTH or len(path) > MAX_DEPTH:  # path: also counts groups left open (no EndGroup)
            raise self.fail("groups nested too deeply", start)
        inner = self.read_sequence(top=False, path=path, opened_at=start, outer_open=open_groups)
        self.depth -= 1
        if not inner or inner[0].members is None:
            self.note(WARNING, "BeginGroup does not start with a group object; read as a plain Group", start, path)
            return Node(CATALOGUE["Group"], {}, inner, [], loc=start)
        group = inner[0]
        group.children.extend(inner[1:])
        group.loc = start
        return group

    # -- table of contents -----------------------------------------------------------------
    def read_toc(self, label: str | None, start: int, path: tuple, top: bool, index: int) -> None:
        end = self.leaf_end(self.pos)
        body = self.pos
        self.pos = end + 1
        info = TocInfo(position=index if top else None)
        try:
            try:
                values = Values.from_span(self.data, self.text, body, end)
            except BadNumber:  # an entry's custom type name may hold number-like words ("Zz0 E"): plain tokens then
                from .text_lex import _tokens_slow

                items: list = []
                _tokens_slow(self.data, self.text, body, end, items)
                values = Values(items)
            nxt = values.next()
            info.ref_seed = int(values.next_number())
            info.type_seed = int(values.next_number())
            info.entry_type = int(values.next_number())
            values.next_number()  # entry size: carried along in text
            n = int(values.next_number())
            entries = {}
            for _ in range(n):
                ref_id = int(values.next_number())
                target = values.next()
                if not isinstance(target, Tok) or not target.endswith(">"):
                    raise Mismatch
                if info.entry_type == 1:
                    # the type name may have spaces (custom types), even all-digit words ("Acme 3"):
                    # take tokens up to the next entry, a number followed by a label reference
                    while not values.at_end():
                        mark = values.mark()
                        if not isinstance(values.next(), Tok):
                            after = values.peek()
                            if isinstance(after, Tok) and after.endswith(">"):
                                values.reset(mark)
                                break
                entries[ref_id] = target[:-1]
            if not values.at_end():
                raise Mismatch
            if not (0 <= info.ref_seed <= 0xFFFFFFFF and -2**31 <= info.type_seed < 2**31 and info.entry_type in (0, 1)
                    and all(0 <= ref_id <= 0xFFFFFFFF for ref_id in entries)):
                raise Mismatch  # numbers the binary TOC cannot hold
        except (Mismatch, BadNumber, ValueError, OverflowError):
            self.note(WARNING, "malformed TableOfContents ignored; references through it stay unresolved", start, path)
            return
        self.toc_seen.append((label, info))
        self.toc_entries.update(entries)
        del nxt  # the next-TOC label: chained text TOCs are merged by reading every TableOfContents

    def finish(self, doc: Document) -> None:
        """Resolve references and TOC entries through labels (after the whole file is read)."""
        if self.toc_seen:
            ours = [info for label, info in self.toc_seen if label is not None and label == self.toc_label] or \
                   [info for _, info in self.toc_seen]
            doc.toc = ours[0]
            doc.toc.chained = len(self.toc_seen)
        lower = None
        entries: dict[int, Node | str] = {}
        for ref_id, label in self.toc_entries.items():
            node = self.labels.get(label)
            if node is None:  # Quesa matches labels case-sensitively; fall back to any case
                if lower is None:
                    lower = {k.lower(): v for k, v in self.labels.items()}
                node = lower.get(label.lower())
            if node is None:
                self.note(WARNING, f"table of contents entry {ref_id} names label {label!r}, which no object carries", 0)
                entries[ref_id] = f"names label {label!r}, which no object carries"
            else:
                entries[ref_id] = node
        link_references(entries, self.refs, lambda severity, message, offset: self.note(severity, message, offset or 0))


def read_text(data: bytes, progress=None) -> Document:
    """``progress(characters_done, total)`` is called every few hundred top-level objects; it may raise to stop."""
    reader = TextReader(data)
    reader.progress = progress
    return reader.read()

