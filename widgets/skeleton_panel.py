"""Read-only Skeleton panel: the bones, animations and events of the game skeleton beside the open model.

Shown when ``NAME.skeleton.rsrc`` (or its AppleDouble/bare forms, see ``model.skeleton.find_skeleton``)
sits beside the open ``NAME.3dmf``.  After every change of the document it re-runs the skeleton check
(one vectorised decomposition, a few ms for a game model) and reports a break at once (``warning`` for
the status bar, ``findings_changed`` for the Findings dock).  *Keep skeleton valid* wraps every edit the
session pushes so one that changes the decomposed points is refused and the document stays unchanged.
"""
from __future__ import annotations

import os

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QCheckBox, QLabel, QSplitter, QTreeWidget, QTreeWidgetItem, QVBoxLayout, QWidget

from threedmf.model.findings import ERROR, WARNING, Finding
from threedmf.model.skeleton import Skeleton, SkeletonGuard, find_skeleton, load_skeleton


class SkeletonPanel(QWidget):
    warning = Signal(str)            # a break of the invariant, for the status bar
    findings_changed = Signal(list)  # the skeleton check's findings after each change
    available = Signal(bool)         # whether the open document has a skeleton beside it

    def __init__(self, session, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("skeletonPanel")
        self.session = session
        self.skeleton: Skeleton | None = None
        self.guard: SkeletonGuard | None = None
        self.current_findings: list[Finding] = []
        self.summary = QLabel("No skeleton beside this model")
        self.summary.setWordWrap(True)
        self.keep_valid = QCheckBox("Keep skeleton valid")
        self.keep_valid.setObjectName("keepSkeletonValid")
        self.keep_valid.setToolTip("Refuse edits that change the model's decomposed points (the game would stop "
                                   "with \"# of points in Reference Model has changed!\" or skin wrongly)")
        self.keep_valid.toggled.connect(self._toggled)
        self.bones = QTreeWidget()
        self.bones.setObjectName("skeletonBones")
        self.bones.setHeaderLabels(["Bone", "Points", "Normals"])
        self.animations = QTreeWidget()
        self.animations.setObjectName("skeletonAnimations")
        self.animations.setHeaderLabels(["Animation / event", "Time", "Type", "Value"])
        split = QSplitter(Qt.Orientation.Vertical)
        split.addWidget(self.bones)
        split.addWidget(self.animations)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.summary)
        layout.addWidget(self.keep_valid)
        layout.addWidget(split, 1)
        filters = getattr(session, "command_filters", None)
        if filters is not None:
            filters.append(self.filter_command)
        session.replaced.connect(self.reload)
        session.changed.connect(self.recheck)
        self.reload()

    # -- the session's edits -------------------------------------------------------------------------
    def filter_command(self, command):
        """What the session pushes instead of ``command``: guarded when the toggle is on."""
        return self.guard.wrap(command) if self.guard is not None else command

    def _toggled(self, on: bool) -> None:
        """Turning the guard on keeps the model as it is now, if that state still matches the skeleton."""
        if self.guard is not None:
            self.guard.keep_valid = on
            if on:
                self.guard.rebase()

    # -- loading -------------------------------------------------------------------------------------------
    def reload(self) -> None:
        """Find and read the skeleton of the session's document; rebuild the trees."""
        doc = self.session.doc
        self.skeleton = self.guard = None
        self.bones.clear()
        self.animations.clear()
        path = find_skeleton(doc.path) if doc.path else None
        if path is None:
            self.summary.setText("No skeleton beside this model")
            self._publish([])
            self.available.emit(False)
            return
        try:
            self.skeleton = load_skeleton(path)
        except (ValueError, OSError) as exc:
            self.summary.setText(f"{os.path.basename(path)} cannot be read: {exc}")
            self._publish([Finding(ERROR, f"skeleton {os.path.basename(path)} cannot be read: {exc}")])
            self.available.emit(True)
            return
        self.guard = SkeletonGuard(doc, self.skeleton, doc.path, keep_valid=self.keep_valid.isChecked())
        self._fill()
        self.available.emit(True)
        self.recheck()

    def _fill(self) -> None:
        skel = self.skeleton
        assert skel is not None
        items: list[QTreeWidgetItem] = []
        for i, bone in enumerate(skel.bones):
            item = QTreeWidgetItem([f"{i}: {bone.name}", str(bone.point_indices.size), str(bone.normal_indices.size)])
            parent = items[bone.parent] if 0 <= bone.parent < i else None
            (parent.addChild(item) if parent is not None else self.bones.addTopLevelItem(item))
            items.append(item)
        self.bones.expandAll()
        for a, anim in enumerate(skel.animations):
            frames = int(anim.keyframe_counts.max()) if anim.keyframe_counts.size else 0
            item = QTreeWidgetItem([f"{a}: {anim.name}", "", f"{len(anim.events)} event(s)", f"≤{frames} key frames"])
            for ev in anim.events:
                item.addChild(QTreeWidgetItem(["event", str(ev.time), str(ev.type), str(ev.value)]))
            self.animations.addTopLevelItem(item)

    # -- checking ------------------------------------------------------------------------------------------
    def recheck(self, *_change) -> None:
        """Run the skeleton check on the document as it is now and report any break."""
        if self.guard is None or self.skeleton is None:
            return
        if self.guard.doc is not self.session.doc:
            return  # a replaced document: reload() follows
        found = self.guard.findings()
        bad = [f for f in found if f.severity in (ERROR, WARNING)]
        name = os.path.basename(self.skeleton.path or "skeleton")
        expected = self.skeleton.reference_point_count
        if bad:
            self.summary.setText(f"{name}: {bad[0].message}")
            self.warning.emit(f"Skeleton: {bad[0].message}")
        else:
            self.summary.setText(f"{name}: {len(self.skeleton.bones)} bones, {len(self.skeleton.animations)} "
                                 f"animations; {expected} decomposed points = {expected} in RelP")
        self._publish(found)

    def _publish(self, found: list[Finding]) -> None:
        if found != self.current_findings:
            self.current_findings = list(found)
            self.findings_changed.emit(list(found))
