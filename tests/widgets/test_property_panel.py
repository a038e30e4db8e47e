"""The property panel, driven through its real widgets: editors shown, edits undoable, attributes, images, raw data."""
from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("PySide6.QtWidgets")
pytest.importorskip("pytestqt")

from PySide6.QtCore import QPoint, Qt  # noqa: E402
from PySide6.QtGui import QColor, QImage  # noqa: E402

from tests.conftest import corpus_root  # noqa: E402
from threedmf.editor.session import Session  # noqa: E402
from threedmf.io import read_bytes  # noqa: E402
from threedmf.io.files import read  # noqa: E402
from threedmf.model import Document, new  # noqa: E402
from threedmf.model.scene.pixels import decode_image, encode_image  # noqa: E402
from threedmf.widgets.field_editors import (ArrayEditor, BoolEditor, ColorEditor, EnumEditor, FlagsEditor,  # noqa: E402
                                            MatrixEditor, NumberEditor, RawEditor, ReadOnlyEditor, StringEditor,
                                            VectorEditor)
from threedmf.widgets.property_panel import PropertyPanel  # noqa: E402

pytestmark = pytest.mark.gui

HEADER = "3DMetafile ( 1 6 Normal toc> )\n"
TRI = "Triangle ( 0 0 0  1 0 0  0 1 0 )"
CONE = "jwwalker_Quesa__Cone_CapAttributesA.3dmf"


def doc_of(body: str) -> Document:
    return read_bytes((HEADER + body).encode())


@pytest.fixture
def make_panel(qtbot):
    def make(doc: Document):
        session = Session(doc)
        panel = PropertyPanel(session)
        qtbot.addWidget(panel)
        panel.resize(520, 800)
        panel.show()
        return session, panel
    return make


def click(qtbot, check) -> None:
    """Click a check box on its indicator (a stretched box's centre may be past its label)."""
    qtbot.mouseClick(check, Qt.LeftButton, pos=QPoint(8, check.height() // 2))


def P(text: str) -> tuple[str, ...]:  # noqa: N802 - a path literal
    return tuple(text.split("/"))


# -- editors for every field kind ---------------------------------------------------------------

def test_corpus_object_shows_an_editor_per_field(make_panel):
    path = corpus_root() / CONE
    if not path.exists():
        pytest.skip("corpus file absent")
    session, panel = make_panel(read(path))
    session.select([P("0")])
    assert panel.findChild(object, "propertyType").text() == "<b>Cone</b>"
    assert list(panel.editors) == ["orientation", "majorRadius", "minorRadius", "origin", "uMin", "uMax", "vMin", "vMax"]
    assert isinstance(panel.editors["origin"], VectorEditor) and isinstance(panel.editors["uMin"], NumberEditor)
    assert [b.value() for b in panel.editors["origin"].boxes] == [0, -2, 0]
    assert panel.editors["uMin"].box.value() == pytest.approx(0.85)
    session.select([P("0/c0")])
    caps = panel.editors["caps"]
    assert isinstance(caps, FlagsEditor)
    assert {c.text(): c.isChecked() for c in caps.checks.values()} == {"Top": False, "Bottom": True, "Interior": True}
    session.select([P("0/c4/c1")])
    assert isinstance(panel.editors["diffuseColor"], ColorEditor)
    assert [b.value() for b in panel.editors["diffuseColor"].boxes] == [0, 1, 1]


@pytest.mark.parametrize("name", ["jwwalker_Quesa__tx-32bit-big.3dmf", "jwwalker_Quesa__TriMesh-face-colors.3dmf", CONE])
def test_every_object_of_a_corpus_file_gets_its_editors(make_panel, name):
    path = corpus_root() / name
    if not path.exists():
        pytest.skip("corpus file absent")
    session, panel = make_panel(read(path))
    for where, node in session.doc.walk(follow_refs=True):
        session.select([where])
        target = node.target if hasattr(node, "target") and node.target is not None else node
        assert list(panel.editors) == list(target.fields), where
        assert (panel.texture is not None) == (target.type_name == "PixmapTexture")
    if name == "jwwalker_Quesa__tx-32bit-big.3dmf":
        session.select([P("0/c1/c0/c0")])
        assert panel.texture.image is not None and panel.texture.image.width() > 0
        session.select([P("0")])
        shader = panel.findChild(object, "source:TextureShader")
        assert shader.text() == "set here" and panel.findChild(object, "value:TextureShader").text() == "TextureShader"


def test_editor_kinds_come_from_the_catalogue(make_panel):
    doc = doc_of("""Matrix ( 1 0 0 0  0 1 0 0  0 0 1 0  2 3 4 1 )
        ShaderUVTransform ( 1 0 0 0 1 0 0 0 1 )
        FillStyle ( Edges )
        ReceiveShadowsStyle ( True )
        Container ( ViewHints ( ) ImageClearColor ( 1 0.5 0.25 0 ) )
        CString ( "hello" )
        TriMesh ( 1 0 0 0 3 0  0 1 2  0 0 0 1 0 0 0 1 0  0 0 0 1 1 0 False )
        Marker ( 0 0 0  -1 2  8 1 1  BigEndian 0xFF )""")
    session, panel = make_panel(doc)
    expect = {
        "0": {"matrix": MatrixEditor}, "1": {"matrix": MatrixEditor}, "2": {"fill": EnumEditor},
        "3": {"receiveShadows": BoolEditor}, "4/c0": {"color": ColorEditor}, "5": {"string": StringEditor},
        "6": {"numTriangles": ReadOnlyEditor, "triangles": ArrayEditor, "points": ArrayEditor,
              "bBoxEmpty": ReadOnlyEditor, "bBoxMin": ReadOnlyEditor},  # the stored box follows the points
        "7": {"xOffset": NumberEditor, "width": NumberEditor, "image": RawEditor},
    }
    for path, kinds in expect.items():
        session.select([P(path)])
        for name, cls in kinds.items():
            assert type(panel.editors[name]) is cls, (path, name)
    session.select([P("0")])
    assert len(panel.editors["matrix"].boxes) == 16 and panel.editors["matrix"].boxes[12].value() == 2
    session.select([P("7")])
    x = panel.editors["xOffset"].box
    assert (x.minimum(), x.maximum()) == (-2 ** 31, 2 ** 31 - 1), "Int32 range"
    assert panel.editors["width"].box.maximum() == 2 ** 32 - 1, "Uns32 range"
    assert panel.editors["image"].size.text() == "1 bytes"


# -- edits: one undo step each, undo restores ------------------------------------------------------

def test_float_edit_one_step_and_undo(make_panel):
    session, panel = make_panel(doc_of("Cylinder ( 1 0 0  0 1 0  0 0 1  0 0 0  0 1 0 1 )"))
    session.select([P("0")])
    box = panel.editors["uMax"].box
    box.setValue(0.25)
    assert session.doc.node_at("0")["uMax"] == pytest.approx(0.25)
    assert session.undo_stack.count() == 1
    session.undo()
    assert session.doc.node_at("0")["uMax"] == 1.0
    assert box.value() == 1.0, "the panel re-reads the document after undo"


def test_spin_box_steps_merge_until_the_gesture_ends(make_panel, qtbot):
    session, panel = make_panel(doc_of("SubdivisionStyle ( Constant 10 10 )"))
    session.select([P("0")])
    box = panel.editors["c1"].box
    for _ in range(5):
        box.stepBy(1)  # arrow clicks / wheel while the box keeps focus
    assert session.doc.node_at("0")["c1"] == 15 and isinstance(session.doc.node_at("0")["c1"], int)
    assert session.undo_stack.count() == 1, "one drag, one undo step"
    box.editingFinished.emit()  # Enter or focus out ends the gesture
    box.stepBy(1)
    assert session.undo_stack.count() == 2
    session.undo()
    session.undo()
    assert session.doc.node_at("0")["c1"] == 10 and box.value() == 10


def test_the_objects_own_layout_decides_the_editor(make_panel):
    session, panel = make_panel(doc_of("SubdivisionStyle ( ScreenSpace 2.5 )"))
    session.select([P("0")])
    assert panel.editors["c1"].box.decimals() > 0, "c1 is a Float32 in the ScreenSpace form"
    panel.editors["c1"].box.setValue(3.25)
    assert session.doc.node_at("0")["c1"] == 3.25


def test_vector_component_edit(make_panel):
    session, panel = make_panel(doc_of("Translate ( 1 2 3 )"))
    session.select([P("0")])
    panel.editors["translate"].boxes[1].setValue(7.5)
    assert session.doc.node_at("0")["translate"] == (1.0, 7.5, 3.0)
    session.undo()
    assert session.doc.node_at("0")["translate"] == (1.0, 2.0, 3.0)


def test_enum_combo_edit(make_panel, qtbot):
    session, panel = make_panel(doc_of("FillStyle ( Filled )"))
    session.select([P("0")])
    combo = panel.editors["fill"].combo
    assert combo.currentText() == "Filled"
    qtbot.keyClick(combo, Qt.Key_Down)
    assert session.doc.node_at("0")["fill"] == 1 and combo.currentText() == "Edges"
    assert session.undo_stack.count() == 1
    session.undo()
    assert session.doc.node_at("0")["fill"] == 0 and combo.currentText() == "Filled"


def test_flag_and_bool_checks(make_panel, qtbot):
    session, panel = make_panel(doc_of("Caps ( Bottom ) CastShadowsStyle ( True )"))
    session.select([P("0")])
    top = next(c for c in panel.editors["caps"].checks.values() if c.text() == "Top")
    click(qtbot, top)
    assert session.doc.node_at("0")["caps"] == 3
    session.undo()
    assert session.doc.node_at("0")["caps"] == 2 and not top.isChecked()
    session.select([P("1")])
    check = panel.editors["castShadows"].check
    click(qtbot, check)
    assert session.doc.node_at("1")["castShadows"] == 0
    session.undo()
    assert session.doc.node_at("1")["castShadows"] == 1 and check.isChecked()


def test_string_edit(make_panel, qtbot):
    session, panel = make_panel(doc_of('CString ( "abc" )'))
    session.select([P("0")])
    line = panel.editors["string"].line
    assert line.text() == "abc"
    line.setText("héllo")
    line.editingFinished.emit()
    assert session.doc.node_at("0")["string"] == "héllo".encode("latin-1")
    session.undo()
    assert session.doc.node_at("0")["string"] == b"abc" and line.text() == "abc"


def test_colour_dialog_previews_are_one_step_and_cancel_undoes_them(make_panel):
    session, panel = make_panel(doc_of("DiffuseColor ( 0.2 0.4 0.6 )"))
    session.select([P("0")])
    editor = panel.editors["diffuseColor"]
    dialog = editor.color_dialog()
    dialog.setCurrentColor(QColor(255, 0, 0))
    dialog.setCurrentColor(QColor(0, 255, 0))
    assert session.doc.node_at("0")["diffuseColor"] == (0.0, 1.0, 0.0)
    assert session.undo_stack.count() == 1, "previews merge"
    dialog.accept()
    assert session.undo_stack.count() == 1
    assert [b.value() for b in editor.boxes] == [0, 1, 0]
    session.undo()
    assert session.doc.node_at("0")["diffuseColor"] == pytest.approx((0.2, 0.4, 0.6))
    dialog = editor.color_dialog()
    dialog.setCurrentColor(QColor(0, 0, 255))
    assert session.doc.node_at("0")["diffuseColor"] == (0.0, 0.0, 1.0)
    dialog.reject()
    assert session.doc.node_at("0")["diffuseColor"] == pytest.approx((0.2, 0.4, 0.6)), "cancel restores"


def test_multi_selection_changes_only_the_edited_component(make_panel):
    session, panel = make_panel(doc_of(
        "DiffuseColor ( 1 0 0 ) DiffuseColor ( 0 0 1 ) DiffuseColor ( 0.5 0.5 0.5 ) FillStyle ( Edges )"))
    session.select([P("0"), P("1"), P("3"), P("2")])
    assert panel.targets == [P("2"), P("0"), P("1")]
    assert "3 DiffuseColor objects" in panel.findChild(object, "propertyTargets").text()
    green = panel.editors["diffuseColor"].boxes[1]
    green.setValue(0.75)
    green.setValue(0.8)
    colours = [session.doc.node_at(str(i))["diffuseColor"] for i in range(3)]
    assert colours == [(1.0, 0.8, 0.0), (0.0, 0.8, 1.0), (0.5, 0.8, 0.5)]
    assert session.doc.node_at("3")["fill"] == 1, "another type is left alone"
    assert session.undo_stack.count() == 1
    session.undo()
    assert [session.doc.node_at(str(i))["diffuseColor"] for i in range(3)] == [(1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.5, 0.5, 0.5)]


def test_multi_selection_flag_bit(make_panel, qtbot):
    session, panel = make_panel(doc_of("Caps ( Bottom ) Caps ( Interior )"))
    session.select([P("1"), P("0")])  # the current (last) one is shown
    top = next(c for c in panel.editors["caps"].checks.values() if c.text() == "Top")
    assert not top.isChecked()
    click(qtbot, top)  # set Top everywhere, keep each object's other bits
    assert [session.doc.node_at(p)["caps"] for p in ("0", "1")] == [3, 5]
    click(qtbot, top)
    assert [session.doc.node_at(p)["caps"] for p in ("0", "1")] == [2, 4]
    assert session.undo_stack.count() == 2


# -- arrays ------------------------------------------------------------------------------------------

def test_table_edit_of_a_point_row(make_panel):
    session, panel = make_panel(doc_of(TRI))
    session.select([P("0")])
    editor = panel.editors["vertices"]
    model = editor.model
    assert (model.rowCount(), model.columnCount()) == (3, 3)
    assert model.data(model.index(1, 0)) == "1"
    assert model.setData(model.index(1, 2), "2.5")
    np.testing.assert_allclose(session.doc.node_at("0")["vertices"][1], [1, 0, 2.5])
    assert session.undo_stack.count() == 1
    assert model.data(model.index(1, 2)) == "2.5"
    session.undo()
    np.testing.assert_allclose(session.doc.node_at("0")["vertices"][1], [1, 0, 0])
    assert model.data(model.index(1, 2)) == "0"
    panel.select_row("vertices", 2)
    assert [i.row() for i in editor.table.selectionModel().selectedRows()] == [2]


def test_picked_vertex_selects_its_row(make_panel):
    from threedmf.model.selection import PartRef

    session, panel = make_panel(doc_of("TriMesh ( 1 0 0 0 3 0  0 1 2  0 0 0 1 0 0 0 1 0  0 0 0 1 1 0 False )"))
    session.select([P("0")], PartRef(P("0"), "vertex", 1))
    table = panel.editors["points"].table
    assert [i.row() for i in table.selectionModel().selectedRows()] == [1]


# -- attributes -----------------------------------------------------------------------------------------

def test_effective_attribute_source_override_and_revert(make_panel, qtbot):
    session, panel = make_panel(doc_of(f"Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) {TRI}"))
    session.select([P("1")])
    source = panel.findChild(object, "source:DiffuseColor")
    button = panel.findChild(object, "attr:DiffuseColor")
    assert source.text() == "inherited from 0:AttributeSet" and button.text() == "Override"
    assert panel.findChild(object, "value:DiffuseColor").text() == "1, 0, 0"
    assert panel.findChild(object, "source:SpecularColor").text() == "default"
    qtbot.mouseClick(button, Qt.LeftButton)
    assert session.doc.node_at("1/c0").type_name == "AttributeSet"
    assert session.doc.node_at("1/c0/c0")["diffuseColor"] == (1.0, 0.0, 0.0)
    source = panel.findChild(object, "source:DiffuseColor")
    button = panel.findChild(object, "attr:DiffuseColor")
    assert source.text() == "set here" and button.text() == "Revert"
    assert session.undo_stack.count() == 1
    qtbot.mouseClick(button, Qt.LeftButton)
    assert session.doc.node_at("1").children == []
    assert panel.findChild(object, "source:DiffuseColor").text().startswith("inherited")
    session.undo()
    assert panel.findChild(object, "source:DiffuseColor").text() == "set here"
    session.undo()
    assert session.doc.node_at("1").children == [] and session.undo_stack.index() == 0


def test_editing_the_inherited_attribute_updates_the_source_row(make_panel):
    session, panel = make_panel(doc_of(f"Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) ) {TRI}"))
    session.select([P("1")])
    from threedmf.model.commands import SetField

    session.push(SetField(P("0/c0"), "diffuseColor", (0.0, 0.0, 1.0)))
    assert panel.findChild(object, "value:DiffuseColor").text() == "0, 0, 1"


# -- images and raw data ------------------------------------------------------------------------------------

def _texture_doc() -> Document:
    rgba = np.zeros((2, 3, 4), np.uint8)
    rgba[..., 3] = 255
    rgba[0, 0, :3] = (255, 0, 0)
    doc = Document()
    doc.roots.append(new("PixmapTexture", **encode_image(rgba)))
    return doc


def test_texture_replace_from_a_png_and_export(make_panel, tmp_path):
    session, panel = make_panel(_texture_doc())
    session.select([P("0")])
    assert panel.texture is not None and panel.texture.image.size().toTuple() == (3, 2)
    image = QImage(4, 5, QImage.Format_RGBA8888)
    image.fill(QColor(10, 200, 30, 255))
    image.setPixelColor(1, 0, QColor(0, 0, 255, 128))
    png = tmp_path / "new.png"
    assert image.save(str(png))
    assert panel.replace_texture_from(str(png))
    node = session.doc.node_at("0")
    pixels = decode_image(node)
    assert pixels.shape == (5, 4, 4)
    assert tuple(pixels[0, 1]) == (0, 0, 255, 128) and tuple(pixels[4, 3]) == (10, 200, 30, 255)
    assert panel.texture.image.size().toTuple() == (4, 5), "the preview follows"
    assert panel.editors["width"].box.value() == 4
    assert session.undo_stack.count() == 1
    out = tmp_path / "out.png"
    panel.export_texture_to(str(out))
    back = QImage(str(out)).convertToFormat(QImage.Format_RGBA8888)
    assert (back.width(), back.height()) == (4, 5) and back.pixelColor(1, 0).alpha() == 128
    session.undo()
    assert decode_image(session.doc.node_at("0")).shape == (2, 3, 4)
    assert panel.texture.image.size().toTuple() == (3, 2)


def test_raw_data_import_and_export(make_panel, tmp_path):
    doc = Document()
    doc.roots.append(new("Unicode", length=3, data=np.frombuffer(b"abc", np.uint8).copy()))
    doc.roots.append(new("Marker", width=8, height=1, rowBytes=1, image=np.array([0xFF], np.uint8)))
    session, panel = make_panel(doc)
    session.select([P("0")])
    src = tmp_path / "in.bin"
    src.write_bytes(b"hello world")
    assert panel.import_raw("data", str(src))
    node = session.doc.node_at("0")
    assert node["data"].tobytes() == b"hello world" and node["length"] == 11, "the count follows"
    assert panel.editors["data"].size.text() == "11 bytes"
    out = tmp_path / "out.bin"
    panel.export_raw("data", str(out))
    assert out.read_bytes() == b"hello world"
    session.undo()
    assert session.doc.node_at("0")["length"] == 3
    session.select([P("1")])
    with pytest.raises(ValueError, match="must be 1 bytes"):
        panel.import_raw("image", str(src))  # a bitmap's size is fixed by rowBytes * height


def test_a_picked_face_names_its_attribute_set_in_the_set_list(make_panel):
    from threedmf.io import read_bytes
    from threedmf.model.selection import PartRef

    doc = read_bytes(b"""3DMetafile ( 1 6 Normal toc> )
    Container ( TriMesh ( 3 0 0 0 4 0  0 1 2  0 2 3  1 2 3  0 0 0 1 0 0 1 1 0 0 1 0  0 0 0 1 1 0 False )
      Container ( FaceAttributeSetList ( 3 Exclude 1 0 )
        Container ( AttributeSet ( ) DiffuseColor ( 1 0 0 ) )
        Container ( AttributeSet ( ) DiffuseColor ( 0 1 0 ) ) ) )""")
    session, panel = make_panel(doc)
    session.select([("0",)], PartRef(("0",), "face", 2))
    assert panel.picked_set == ("0", "c0", "c1"), "face 0 is excluded: face 2 has the second set"
    assert "Picked face 2" in panel.picked_label.text() and not panel._picked_row.isHidden()
    panel.select_picked_attribute_set()
    assert session.selection.paths == (("0", "c0", "c1"),)
    assert panel._picked_row.isHidden(), "showing another object forgets the pick"
