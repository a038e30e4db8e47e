"""The object tree panel: a filter line, the lazy document tree, and a flat list of filter matches.

Selection is the session's: a click selects paths in ``session.selection``,
and a selection made elsewhere (the 3D view, a jump to a definition) is
shown here with its rows revealed.  A guard flag keeps the two directions
from echoing each other.  While the filter has text, a flat list of the
matches replaces the tree (a filtered tree of 100k objects would have to
visit every row; the flat list only looks at the document once).
"""
from __future__ import annotations

from PySide6.QtCore import QItemSelection, QItemSelectionModel, QModelIndex, QPoint, Qt, QTimer, Signal
from PySide6.QtGui import QAction
from PySide6.QtWidgets import (QAbstractItemView, QHeaderView, QLineEdit, QMenu, QStackedWidget, QTableView, QTreeView,
                               QVBoxLayout, QWidget)

from threedmf.model.paths import Path, sort_paths

from .session_api import SessionAPI
from .tree_model import NAME, VISIBLE, DocumentTreeModel, FilterResultsModel

_SELECT = QItemSelectionModel.SelectionFlag
FILTER_DELAY_MS = 120  # typing pauses this long before the document is searched


class _TreeView(QTreeView):
    """A QTreeView that hands printable keystrokes to the filter instead of its own keyboard search."""

    typed = Signal(str)

    def keyPressEvent(self, event) -> None:
        text = event.text()
        mods = event.modifiers() & ~Qt.KeyboardModifier.ShiftModifier & ~Qt.KeyboardModifier.KeypadModifier
        if text and text.isprintable() and not text.isspace() and not mods:
            self.typed.emit(text)
            return
        super().keyPressEvent(event)


class ObjectTree(QWidget):
    """Tree of the session's document with filter, selection sync, drag-and-drop moves and a context menu."""

    def __init__(self, session: SessionAPI, parent: QWidget | None = None):
        super().__init__(parent)
        self.setObjectName("objectTree")
        self.session = session
        self._syncing = False
        self._actions: list[QAction] = []

        self.model = DocumentTreeModel(session, self)
        self.results_model = FilterResultsModel(session, self)

        self.filter_edit = QLineEdit(self)
        self.filter_edit.setObjectName("objectTreeFilter")
        self.filter_edit.setPlaceholderText("Filter by type or label")
        self.filter_edit.setClearButtonEnabled(True)
        self.filter_edit.installEventFilter(self)

        self.view = _TreeView(self)
        self.view.setObjectName("objectTreeView")
        self.view.setModel(self.model)
        self.view.setUniformRowHeights(True)  # needed for 100k rows: no per-row height queries
        self.view.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.view.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.view.setDragEnabled(True)
        self.view.setAcceptDrops(True)
        self.view.setDropIndicatorShown(True)
        self.view.setDragDropMode(QAbstractItemView.DragDropMode.DragDrop)
        self.view.setDefaultDropAction(Qt.DropAction.MoveAction)
        self.view.setContextMenuPolicy(Qt.ContextMenuPolicy.CustomContextMenu)
        _columns(self.view.header())

        self.results = QTableView(self)
        self.results.setObjectName("objectTreeResults")
        self.results.setModel(self.results_model)
        self.results.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.results.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.results.setShowGrid(False)
        self.results.setWordWrap(False)
        self.results.verticalHeader().hide()
        self.results.verticalHeader().setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
        self.results.verticalHeader().setDefaultSectionSize(self.fontMetrics().height() + 4)
        self.results.horizontalHeader().setSectionResizeMode(0, QHeaderView.ResizeMode.Stretch)
        self.results.horizontalHeader().setSectionResizeMode(1, QHeaderView.ResizeMode.Interactive)
        self.results.horizontalHeader().resizeSection(1, 12 * self.fontMetrics().averageCharWidth())
        self.results.setContextMenuPolicy(Qt.ContextMenuPolicy.CustomContextMenu)

        self.stack = QStackedWidget(self)
        self.stack.addWidget(self.view)
        self.stack.addWidget(self.results)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.setSpacing(2)
        layout.addWidget(self.filter_edit)
        layout.addWidget(self.stack)

        self._filter_timer = QTimer(self)
        self._filter_timer.setSingleShot(True)
        self._filter_timer.setInterval(FILTER_DELAY_MS)
        self._filter_timer.timeout.connect(lambda: self.apply_filter(self.filter_edit.text()))
        self.filter_edit.textChanged.connect(lambda _text: self._filter_timer.start())

        self.view.selectionModel().selectionChanged.connect(self._on_view_selection)
        self.results.selectionModel().selectionChanged.connect(self._on_view_selection)
        self.view.typed.connect(self._on_typed)
        self.view.doubleClicked.connect(self._on_double_click)
        self.results.doubleClicked.connect(self._on_result_double_click)
        self.view.customContextMenuRequested.connect(lambda pos: self._show_menu(self.view, pos))
        self.results.customContextMenuRequested.connect(lambda pos: self._show_menu(self.results, pos))
        session.selection_changed.connect(self._on_session_selection)
        session.changed.connect(self._on_changed)
        session.replaced.connect(self._on_replaced)

    # -- queries -------------------------------------------------------------------------
    @property
    def filtering(self) -> bool:
        """True while the flat list of filter matches is shown instead of the tree."""
        return self.stack.currentWidget() is self.results

    def index_of(self, path: Path, column: int = NAME) -> QModelIndex:
        return self.model.index_of(path, column)

    def selected_paths(self) -> list[Path]:
        """Selected objects in document order, the view's current row last (it is what the panel shows)."""
        if self.filtering:
            rows = self.results.selectionModel().selectedRows(0)
            paths = [self.results_model.path_at(i.row()) for i in rows]
            current = self.results_model.path_at(self.results.currentIndex().row())
        else:
            rows = self.view.selectionModel().selectedRows(NAME)
            paths = [self.model.path_of(i) for i in rows]
            current = self.model.path_of(self.view.currentIndex())
        ordered = sort_paths(p for p in paths if p)
        if current in ordered:
            ordered.remove(current)
            ordered.append(current)
        return ordered

    # -- revealing ---------------------------------------------------------------------
    def reveal(self, path: Path) -> QModelIndex:
        """Expand the ancestors of ``path`` and scroll to it (its own subtree stays as it is)."""
        index = self.index_of(path)
        if index.isValid():
            self._expand_ancestors(index)
            self.view.scrollTo(index, QAbstractItemView.ScrollHint.EnsureVisible)
        return index

    def _expand_ancestors(self, index: QModelIndex) -> None:
        chain = []
        parent = index.parent()
        while parent.isValid():
            chain.append(parent)
            parent = parent.parent()
        for ancestor in reversed(chain):
            if not self.view.isExpanded(ancestor):
                self.view.expand(ancestor)

    # -- selection sync --------------------------------------------------------------------
    def _on_view_selection(self, *_args) -> None:
        if self._syncing:
            return
        self._syncing = True
        try:
            self.session.select(self.selected_paths())
        finally:
            self._syncing = False

    def _on_session_selection(self, _added, _removed) -> None:
        if not self._syncing:
            self.show_session_selection()

    def show_session_selection(self) -> None:
        """Select and reveal the session's selection in the tree (and in the match list while filtering)."""
        self.model.sync()  # the session announces selection before the change that caused it
        paths = list(self.session.selection.paths)
        current = self.session.selection.current
        self._syncing = True
        try:
            selection = QItemSelection()
            for path in paths:
                index = self.model.index_of(path)
                if index.isValid():
                    selection.select(index, index.siblingAtColumn(VISIBLE))
            model = self.view.selectionModel()
            model.select(selection, _SELECT.ClearAndSelect | _SELECT.Rows)
            for path in paths[-200:]:  # enough to show a rubber-band pick; 100k expansions would stall
                index = self.model.index_of(path)
                if index.isValid():
                    self._expand_ancestors(index)
            if current is not None:
                index = self.reveal(current)
                if index.isValid():
                    model.setCurrentIndex(index, _SELECT.NoUpdate)
            if self.filtering:
                self._select_results(paths, current)
        finally:
            self._syncing = False

    def _select_results(self, paths: list[Path], current: Path | None) -> None:
        selection = QItemSelection()
        for path in paths:
            row = self.results_model.row_of(path)
            if row is not None:
                index = self.results_model.index(row, 0)
                selection.select(index, index.siblingAtColumn(1))
        model = self.results.selectionModel()
        model.select(selection, _SELECT.ClearAndSelect | _SELECT.Rows)
        row = self.results_model.row_of(current) if current is not None else None
        if row is not None:
            index = self.results_model.index(row, 0)
            model.setCurrentIndex(index, _SELECT.NoUpdate)
            self.results.scrollTo(index)

    # -- filter ---------------------------------------------------------------------------
    def apply_filter(self, text: str) -> None:
        """Show the objects whose type or label contains ``text`` (empty: the tree again)."""
        self._filter_timer.stop()
        if self.filter_edit.text() != text:
            self.filter_edit.blockSignals(True)
            self.filter_edit.setText(text)
            self.filter_edit.blockSignals(False)
        self.results_model.set_filter(text)
        self.stack.setCurrentWidget(self.results if text.strip() else self.view)
        self.show_session_selection()

    def focus_filter(self) -> None:
        """Put the cursor in the filter (the window binds its Find shortcut here; a second binding would clash)."""
        self.filter_edit.setFocus(Qt.FocusReason.ShortcutFocusReason)
        self.filter_edit.selectAll()

    def _on_typed(self, text: str) -> None:
        self.filter_edit.setFocus(Qt.FocusReason.OtherFocusReason)
        self.filter_edit.setText(self.filter_edit.text() + text)

    def eventFilter(self, watched, event) -> bool:  # noqa: N802 - Qt's name
        if watched is self.filter_edit and event.type() == event.Type.KeyPress:
            if event.key() == Qt.Key.Key_Escape:
                self.apply_filter("")
                self.view.setFocus()
                return True
            if event.key() == Qt.Key.Key_Down:
                (self.results if self.filtering else self.view).setFocus()
                return True
        return super().eventFilter(watched, event)

    # -- document changes ---------------------------------------------------------------
    def _on_changed(self, change) -> None:
        if change.structure:
            self.results_model.invalidate()
            if self.filtering:
                self._filter_timer.start()
        elif self.filtering:
            self.results.viewport().update()

    def _on_replaced(self) -> None:
        self.results_model.invalidate()
        if self.filtering:
            self.apply_filter(self.filter_edit.text())

    # -- context menu and double click ---------------------------------------------------
    def set_context_actions(self, actions: list[QAction]) -> None:
        """The actions the right-click menu offers (the window builds them; ``None`` entries are separators)."""
        self._actions = list(actions)

    def context_menu(self) -> QMenu:
        """The menu a right click shows (built fresh so it reflects the actions' current state)."""
        menu = QMenu(self)
        for action in self._actions:
            if action is None or action.isSeparator():
                menu.addSeparator()
            else:
                menu.addAction(action)
        return menu

    def _show_menu(self, view: QAbstractItemView, pos: QPoint) -> None:
        menu = self.context_menu()
        if not menu.isEmpty():
            menu.exec(view.viewport().mapToGlobal(pos))

    def jump_to_definition(self, path: Path) -> bool:
        """Select the object a Reference at ``path`` stands for, where it is defined."""
        definition = self.model.definition_path(path)
        if definition is None:
            return False
        self.session.select([definition])
        return True

    def _on_double_click(self, index: QModelIndex) -> None:
        path = self.model.path_of(index.siblingAtColumn(NAME))
        if path is not None:
            self.jump_to_definition(path)

    def _on_result_double_click(self, index: QModelIndex) -> None:
        """Leave the match list for the tree, at the object double-clicked."""
        path = self.results_model.path_at(index.row())
        self.apply_filter("")
        if path is not None:
            self.session.select([path])
            self.view.setFocus()


def _columns(header: QHeaderView) -> None:
    """Name stretches, the check box column is fixed: measuring contents would format 1000 rows per layout."""
    header.setStretchLastSection(False)
    header.setSectionResizeMode(NAME, QHeaderView.ResizeMode.Stretch)
    header.setSectionResizeMode(VISIBLE, QHeaderView.ResizeMode.Fixed)
    header.resizeSection(VISIBLE, max(header.sectionSizeFromContents(VISIBLE).width(), 28))
