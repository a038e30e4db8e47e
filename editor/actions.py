"""The menu bar, built from tables: File, Edit, View, Help.

Each row names an action, its text, its shortcut (a standard key where Qt
has one, so platforms get their own conventions) and the method it calls on
the window.  Keeping the menus as data keeps the main window short and every
shortcut visible in one place.
"""
from __future__ import annotations

from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import QMenu, QMessageBox

SK = QKeySequence.StandardKey

#: (object name, text, shortcut, "attribute.path.of.slot" on the window); None = separator; "recent" = submenu.
FILE_MENU = [
    ("new", "&New", SK.New, "file_ops.new_document"),
    ("open", "&Open…", SK.Open, "file_ops.open_dialog"),
    "recent",
    None,
    ("save", "&Save", SK.Save, "file_ops.save"),
    ("save_as", "Save &As…", SK.SaveAs, "file_ops.save_as_dialog"),
    ("revert", "Re&vert to Saved", None, "file_ops.revert"),
    None,
    ("import", "&Import…", "Ctrl+Shift+I", "interop.import_dialog"),
    ("export", "&Export…", "Ctrl+Shift+E", "interop.export_dialog"),
    ("save_for_target", "Save for &Target…", None, "target_save.save_dialog"),
    None,
    ("close", "&Close", SK.Close, "close"),
    ("quit", "&Quit", SK.Quit, "quit"),
]

#: View-only visibility (issue 12: model banks): what the 3D view draws, never the file.
VISIBILITY_MENU = [
    ("isolate", "&Isolate Selection", "I", "isolate_selection"),
    ("hide", "&Hide Selection", "H", "hide_selection"),
    ("show_all", "Show &All", "Alt+H", "show_all"),
]

HELP_MENU = [
    ("about", "&About 3DMF Studio", None, "about"),
]


def _resolve(window, dotted: str):
    target = window
    for part in dotted.split("."):
        target = getattr(target, part)
    return target


def make_action(window, name: str, text: str, key, slot: str) -> QAction:
    action = QAction(text, window)
    action.setObjectName(f"action_{name}")
    if key is not None:
        action.setShortcut(QKeySequence(key) if not isinstance(key, QKeySequence) else key)
    action.triggered.connect(lambda _=False, s=slot: _resolve(window, s)())
    return action


def build_menus(window) -> dict[str, QAction]:
    """Fill ``window.menuBar()``; returns every window-level action by name (tests trigger them)."""
    actions: dict[str, QAction] = {}
    bar = window.menuBar()

    file_menu = bar.addMenu("&File")
    file_menu.setObjectName("fileMenu")
    for row in FILE_MENU:
        if row is None:
            file_menu.addSeparator()
        elif row == "recent":
            recent = file_menu.addMenu("Open &Recent")
            recent.setObjectName("recentMenu")
            recent.aboutToShow.connect(lambda m=recent: fill_recent(window, m))
            window.recent_menu = recent
        else:
            actions[row[0]] = make_action(window, *row)
            file_menu.addAction(actions[row[0]])

    edit_menu = bar.addMenu("&Edit")
    edit_menu.setObjectName("editMenu")
    stack = window.session.undo_stack
    undo, redo = stack.createUndoAction(window, "&Undo"), stack.createRedoAction(window, "&Redo")
    undo.setShortcut(SK.Undo)
    redo.setShortcut(SK.Redo)
    undo.setObjectName("action_undo")
    redo.setObjectName("action_redo")
    actions["undo"], actions["redo"] = undo, redo
    edit_menu.addActions([undo, redo])
    edit_menu.addSeparator()
    for entry in window.edit.menu_entries():
        if entry is None:
            edit_menu.addSeparator()
        elif isinstance(entry, QMenu):
            edit_menu.addMenu(entry)
        else:
            edit_menu.addAction(entry)
    edit_menu.addSeparator()
    actions["find"] = make_action(window, "find", "&Find…", SK.Find, "focus_find")
    edit_menu.addAction(actions["find"])
    actions.update(window.edit.actions)

    view_menu = bar.addMenu("&View")
    view_menu.setObjectName("viewMenu")
    for dock in window.docks():
        view_menu.addAction(dock.toggleViewAction())
    view_menu.addSeparator()
    view_menu.addActions(window.scene_view.actions_list())
    view_menu.addActions(window.scene_view.handles.actions_list())  # Q select, W move, E rotate, R scale
    view_menu.addAction(window.scene_view.measure.action)  # M: distance of two picks, angle of three
    view_menu.addSeparator()
    for row in VISIBILITY_MENU:
        actions[row[0]] = make_action(window, *row)
        view_menu.addAction(actions[row[0]])
    view_menu.addSeparator()
    actions["reset_layout"] = make_action(window, "reset_layout", "Reset &Layout", None, "reset_layout")
    view_menu.addAction(actions["reset_layout"])
    view_menu.addSeparator()
    view_menu.addMenu(_target_menu(window, actions))

    help_menu = bar.addMenu("&Help")
    help_menu.setObjectName("helpMenu")
    for row in HELP_MENU:
        actions[row[0]] = make_action(window, *row)
        help_menu.addAction(actions[row[0]])
    for action in actions.values():
        if action.parent() is window and action not in window.actions():
            window.addAction(action)  # shortcuts work even when the menu bar is hidden
    return actions


def _target_menu(window, actions: dict[str, QAction]) -> QMenu:
    """View > Check for Target: one action per game profile (model.targets.PROFILES)."""
    from threedmf.model.targets import PROFILES

    menu = QMenu("Check for &Target", window)
    menu.setObjectName("checkTargetMenu")
    for name in PROFILES:
        action = QAction(TARGET_TITLES.get(name, name), window)
        action.setObjectName(f"action_check_target_{name}")
        action.triggered.connect(lambda _=False, n=name: check_for_target(window, n))
        actions[f"check_target_{name}"] = action
        menu.addAction(action)
    return menu


#: Menu text of each target profile.
TARGET_TITLES = {"pomme": "&Pomme (Pangea game ports: Bugdom, Nanosaur, Otto Matic…)"}


def check_for_target(window, name: str) -> list:
    """Run the target check into the Findings dock, bring the dock forward and say the verdict in the status bar."""
    from threedmf.model.targets import refuses

    found = window.findings.check_target(name)
    dock = window.findings.parentWidget()
    if dock is not None:
        dock.show()
        dock.raise_()
    errors = sum(f.severity == "error" for f in found)
    verdict = (f"{name}: the game would refuse this file ({errors} error(s))" if refuses(found)
               else f"{name}: the game loads this file ({len(found)} warning(s))")
    window.statusBar().showMessage(verdict, 10000)
    return found


def fill_recent(window, menu: QMenu) -> None:
    """The recent files, newest first; missing files are shown disabled."""
    import os

    menu.clear()
    files = window.settings.recent_files()
    for i, path in enumerate(files):
        action = menu.addAction(f"&{i + 1} {os.path.basename(path)}" if i < 9 else os.path.basename(path))
        action.setToolTip(path)
        action.setData(path)
        action.setEnabled(os.path.exists(path))
        action.triggered.connect(lambda _=False, p=path: window.file_ops.open_path(p))
    if not files:
        menu.addAction("(none)").setEnabled(False)


def about(window) -> None:
    from .preferences import about_text

    QMessageBox.about(window, "About 3DMF Studio", about_text())
