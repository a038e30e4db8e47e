"""Checks of the test environment itself: the headless Qt + VTK stack renders.

(That the pure library does not drag the GUI stack in is checked module by module in test_layers.py.)
"""

from __future__ import annotations

import pytest

BACKGROUND = (26, 51, 102)  # 0-255 RGB, a colour nothing else in the scene has


@pytest.mark.gui
def test_qt_vtk_renders_red_cube_headless(request):
    # Skipped, not an error, on a machine without the GUI stack (pytest tests/model tests/io must run there).
    pytest.importorskip("PySide6.QtWidgets")
    pytest.importorskip("pytestqt")
    pytest.importorskip("pyvistaqt")
    qtbot = request.getfixturevalue("qtbot")
    import numpy as np
    import pyvista as pv
    from pyvistaqt import QtInteractor
    from PySide6.QtWidgets import QApplication, QMainWindow

    window = QMainWindow()
    qtbot.addWidget(window)
    plotter = QtInteractor(window, multi_samples=0)
    try:
        window.setCentralWidget(plotter.interactor)
        window.resize(640, 480)
        plotter.set_background([c / 255 for c in BACKGROUND])
        plotter.add_mesh(pv.Cube(), color="red")
        plotter.view_xy()  # camera on +z looking down -z: the cube's +z face head-on
        window.show()
        qtbot.waitExposed(window)
        plotter.render()
        QApplication.processEvents()

        # The frame as VTK rendered it.
        image = plotter.screenshot(return_img=True)
        assert image is not None and image.ndim == 3 and image.shape[0] > 100 and image.shape[1] > 100
        h, w = image.shape[:2]
        r, g, b = (int(v) for v in image[h // 2, w // 2, :3])
        assert r > 150 and g < 60 and b < 60, f"centre pixel {(r, g, b)} is not red"
        corner = tuple(int(v) for v in image[2, 2, :3])
        assert np.allclose(corner, BACKGROUND, atol=3), f"corner pixel {corner} is not the background"

        # The same frame as Qt shows it in the window.
        grabbed = plotter.interactor.grab().toImage()
        gw, gh = grabbed.width(), grabbed.height()
        centre = grabbed.pixelColor(gw // 2, gh // 2)
        assert centre.red() > 150 and centre.green() < 60 and centre.blue() < 60, (
            f"grabbed centre pixel {centre.getRgb()[:3]} is not red"
        )
        qcorner = grabbed.pixelColor(2, 2).getRgb()[:3]
        assert np.allclose(qcorner, BACKGROUND, atol=3), f"grabbed corner {qcorner} is not the background"
    finally:
        plotter.close()

