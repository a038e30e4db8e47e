"""The 3DMF Studio application: the ``3dmf`` command line and the desktop editor.

* :mod:`.cli` - ``3dmf info | tree | validate | convert | render | pick | edit``; the non-GUI commands import only
  the model and io layers, so they run on machines without Qt or a display;
* :mod:`.app` - starting the editor (``3dmf edit``, ``python -m threedmf.editor``) and crash recovery;
* :mod:`.main_window` - the window, assembled from :mod:`.actions` (menus), :mod:`.edit_actions`,
  :mod:`.file_ops` (open, save, the unsaved-changes and changed-on-disk questions), :mod:`.loader`,
  :mod:`.autosave`, :mod:`.console` and :mod:`.settings`, all talking to one :class:`.session.Session`.

Importing this package imports none of them: the command line must not pay for Qt.
"""
