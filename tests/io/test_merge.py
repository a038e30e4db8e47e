"""``3dmf merge``: edits of an exported GLB come back into the original, and nothing else changes.

The issue's test: export a corpus game model, change one mesh's UVs and one texture with pygltflib, merge;
the changed objects carry the new data, and every other object's bytes are the original's.  "Every other
object" is checked on the files themselves: both are cut into their plain (leaf) objects by the binary
framing alone (type, size, data; Container and BeginGroup opened), and the two lists must agree except for
the objects the edit changed.  The TOC holds file offsets (which move when a texture grows), so it is the
one structural object left out; Container sizes follow their contents and are not objects themselves.
"""
from __future__ import annotations

import io
import struct
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import corpus_root

pygltflib = pytest.importorskip("pygltflib")
PIL = pytest.importorskip("PIL.Image")
pytest.importorskip("threedmf.io.gltf_export")

from threedmf.io import read, write, write_bytes  # noqa: E402
from threedmf.io.interop import InteropError, export_document  # noqa: E402
from threedmf.io.merge import load_gltf, merge_into  # noqa: E402
from threedmf.model.commands import History  # noqa: E402
from threedmf.model.scene import evaluate  # noqa: E402
from threedmf.model.scene.pixels import decode_image  # noqa: E402

GAME_MODEL = "jorio_Bugdom__Global_Models2.3dmf"  # 14 textured TriMeshes in groups


def game_model() -> Path:
    path = corpus_root() / GAME_MODEL
    if not path.exists():
        pytest.skip(f"3DMF corpus not found at {corpus_root()} (set THREEDMF_CORPUS)")
    return path


def leaf_objects(data: bytes) -> list[tuple[str, bytes]]:
    """Every plain object of a big-endian binary 3DMF file, in file order, as (type, whole object bytes)."""
    out: list[tuple[str, bytes]] = []

    def walk(start: int, end: int) -> None:
        pos = start
        while pos + 8 <= end:
            kind = data[pos:pos + 4]
            size = struct.unpack(">I", data[pos + 4:pos + 8])[0]
            body = pos + 8
            if kind in (b"cntr", b"bgng"):
                walk(body, body + size)
            else:
                out.append((kind.decode("latin-1"), data[pos:body + size]))
            pos = body + size

    walk(16 + 8, len(data))  # after the 3DMF header object
    return out


def _blob_view(g, accessor: int) -> tuple[int, int]:
    acc = g.accessors[accessor]
    view = g.bufferViews[acc.bufferView]
    return (view.byteOffset or 0) + (acc.byteOffset or 0), acc.count


def _edit(glb: bytes, uv_node: int, texture_node: int, rgba: np.ndarray) -> bytes:
    """Squeeze one node's UVs into the middle of the texture and give another node a new PNG."""
    g = pygltflib.GLTF2.load_from_bytes(glb)
    blob = bytearray(g.binary_blob())
    prim = g.meshes[g.nodes[uv_node].mesh].primitives[0]
    offset, count = _blob_view(g, prim.attributes.TEXCOORD_0)
    uv = np.frombuffer(bytes(blob), "<f4", count * 2, offset).reshape(-1, 2).copy()
    uv[:, 0] = uv[:, 0] * 0.5 + 0.25
    blob[offset:offset + uv.nbytes] = uv.astype("<f4").tobytes()
    prim = g.meshes[g.nodes[texture_node].mesh].primitives[0]
    image = g.textures[g.materials[prim.material].pbrMetallicRoughness.baseColorTexture.index].source
    png = io.BytesIO()
    PIL.fromarray(rgba).save(png, "PNG")
    while len(blob) % 4:
        blob.append(0)
    g.bufferViews.append(pygltflib.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(png.getvalue())))
    blob += png.getvalue()
    g.images[image].bufferView = len(g.bufferViews) - 1
    g.buffers[0].byteLength = len(blob)
    g.set_binary_blob(bytes(blob))
    return b"".join(g.save_to_bytes())


def _items(doc) -> dict[str, object]:
    return {"/".join(item.path): item for item in evaluate(doc).items}


def test_merge_carries_the_edits_and_keeps_every_other_object_byte_identical(tmp_path):
    src = game_model()
    original_bytes = src.read_bytes()
    doc = read(src)
    glb = export_document(doc, "glb", "model").files["model.glb"]
    g = pygltflib.GLTF2.load_from_bytes(glb)
    uv_node, texture_node = 1, 3
    uv_path, texture_path = g.nodes[uv_node].extras["3dmf_path"], g.nodes[texture_node].extras["3dmf_path"]
    rgba = np.zeros((16, 32, 4), np.uint8)
    rgba[..., 0], rgba[..., 3], rgba[:8, :, 1] = 200, 255, 90
    edited = tmp_path / "edited.glb"
    edited.write_bytes(_edit(glb, uv_node, texture_node, rgba))

    out = tmp_path / "merged.3dmf"
    from threedmf.editor.cli import main

    report = tmp_path / "merge.json"
    assert main(["merge", str(src), str(edited), "-o", str(out), "--report", str(report)]) == 0
    import json

    data = json.loads(report.read_text())
    assert data["status"] == "ok" and data["counts"] == {"objects": 2, "textures": 1} and data["losses"] == []
    assert data["input"] == str(edited) and data["output"] == str(out)
    merged = read(out)
    before, after = _items(doc), _items(merged)
    # the changed objects carry the new data (UVs within float32 rounding of the v flip)
    assert np.allclose(after[uv_path].uvs[:, 0], before[uv_path].uvs[:, 0] * 0.5 + 0.25, atol=1e-6)
    assert np.array_equal(after[uv_path].uvs[:, 1], before[uv_path].uvs[:, 1])  # v untouched: kept bit for bit
    assert np.array_equal(decode_image(after[texture_path].texture), rgba)
    assert not np.array_equal(decode_image(before[texture_path].texture)[:16, :32], rgba)
    for path in before:  # every drawn object's geometry is unchanged
        assert np.array_equal(after[path].points, before[path].points)
        if path != uv_path:
            assert np.array_equal(after[path].uvs, before[path].uvs)
    # the file: every plain object is byte-identical except the UV array and the texture
    old, new = leaf_objects(original_bytes), leaf_objects(out.read_bytes())
    assert [k for k, _ in old] == [k for k, _ in new]
    differing = [(i, k) for i, ((k, a), (_, b)) in enumerate(zip(old, new)) if a != b and k != "toc "]
    assert sorted(k for _, k in differing) == ["atar", "txmm"], differing


def test_merging_an_unedited_export_changes_nothing():
    src = game_model()
    doc = read(src)
    glb = export_document(doc, "glb", "model").files["model.glb"]
    history = History(doc)
    report = merge_into(doc, load_gltf(glb), history)
    assert report.counts["objects"] == 0 and not report.losses
    assert len(history) == 0
    assert write_bytes(doc) == src.read_bytes()


def _mesh_doc():
    from threedmf.model import new
    from threedmf.model.document import Document
    from threedmf.model.node import Node
    from threedmf.model import CATALOGUE

    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    tris = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
    mesh = new("TriMesh", points=pts, triangles=tris, numPoints=4, numTriangles=2)
    uv = Node(CATALOGUE["AttributeArray"], {"attributeType": 1, "reserved": 0, "positionOfArray": 2, "positionInArray": 0,
                                             "useArrayFlag": 0, "values": pts[:, :2].copy()}, [])
    mesh.children.append(uv)
    mesh.fields["numVertexAttributeTypes"] = 1
    doc = Document()
    doc.roots.append(new("Translate", translate=(10.0, 0.0, 0.0)))
    doc.roots.append(mesh)
    return doc


def test_positions_go_back_into_local_space_and_a_new_topology_replaces_the_mesh(tmp_path):
    doc = _mesh_doc()
    glb = export_document(doc, "glb", "m").files["m.glb"]
    g = pygltflib.GLTF2.load_from_bytes(glb)
    node = next(i for i, n in enumerate(g.nodes) if n.mesh is not None)
    blob = bytearray(g.binary_blob())
    offset, count = _blob_view(g, g.meshes[g.nodes[node].mesh].primitives[0].attributes.POSITION)
    pos = np.frombuffer(bytes(blob), "<f4", count * 3, offset).reshape(-1, 3).copy()
    assert pos[:, 0].min() == 10.0  # the exporter wrote world space
    pos[:, 2] += 2.0  # lift the square in world space
    blob[offset:offset + pos.nbytes] = pos.astype("<f4").tobytes()
    g.set_binary_blob(bytes(blob))
    history = History(doc)
    report = merge_into(doc, load_gltf(b"".join(g.save_to_bytes())), history)
    mesh = doc.roots[1]
    assert report.counts["objects"] == 1 and not report.losses, report.losses
    assert np.array_equal(mesh["points"][:, 2], np.full(4, 2.0, np.float32))
    assert np.array_equal(mesh["points"][:, 0], np.array([0, 1, 1, 0], np.float32))  # local, not world
    assert tuple(mesh["bBoxMin"])[2] == 2.0  # the stored box followed the points
    history.undo()
    assert np.array_equal(doc.roots[1]["points"][:, 2], np.zeros(4, np.float32))

    # a different topology: one triangle only
    g = pygltflib.GLTF2.load_from_bytes(glb)
    prim = g.meshes[g.nodes[node].mesh].primitives[0]
    acc = g.accessors[prim.indices]
    acc.count = 3
    report = merge_into(doc, load_gltf(b"".join(g.save_to_bytes())))
    # the export carries no UVs for an untextured mesh, so the UV array cannot follow the new topology
    assert sorted(loss.feature for loss in report.losses) == ["attribute-dropped", "mesh-replaced"]
    assert report.counts.get("replaced meshes") == 1
    assert doc.roots[1]["numTriangles"] == 1 and doc.roots[1].children == []
    again = read(_write(doc, tmp_path / "r.3dmf"))
    assert again.roots[1]["numTriangles"] == 1


def _write(doc, path: Path) -> Path:
    write(doc, path, encoding="binary")
    return path


def test_bad_edited_files_are_one_line_errors(tmp_path, capsys):
    from threedmf.editor.cli import main

    src = tmp_path / "m.3dmf"
    _write(_mesh_doc(), src)
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"glTF\x02\0\0\0junk")
    plain = tmp_path / "plain.glb"
    plain.write_bytes(b"".join(pygltflib.GLTF2(nodes=[pygltflib.Node(name="x")]).save_to_bytes()))
    for edited in (bad, plain, tmp_path / "missing.glb"):
        assert main(["merge", str(src), str(edited), "-o", str(tmp_path / "out.3dmf")]) == 1
        err = capsys.readouterr().err
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
        assert not (tmp_path / "out.3dmf").exists()
    with pytest.raises(InteropError):
        merge_into(read(src), load_gltf(plain.read_bytes()))


def test_vertex_colours_come_back_and_untouched_channels_keep_their_bits():
    from threedmf.model import CATALOGUE
    from threedmf.model.node import Node

    doc = _mesh_doc()
    mesh = doc.roots[1]
    colours = np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6], [0.7, 0.8, 0.9], [0.3, 0.3, 0.3]], np.float32)
    mesh.children.append(Node(CATALOGUE["AttributeArray"], {"attributeType": 5, "reserved": 0, "positionOfArray": 2,
                                                             "positionInArray": 1, "useArrayFlag": 0, "values": colours}, []))
    mesh.fields["numVertexAttributeTypes"] = 2
    glb = export_document(doc, "glb", "m").files["m.glb"]
    g = pygltflib.GLTF2.load_from_bytes(glb)
    prim = next(m.primitives[0] for m in g.meshes)
    acc = g.accessors[prim.attributes.COLOR_0]
    offset, count = _blob_view(g, prim.attributes.COLOR_0)
    width = {"VEC3": 3, "VEC4": 4}[acc.type]
    blob = bytearray(g.binary_blob())
    values = np.frombuffer(bytes(blob), "<f4", count * width, offset).reshape(-1, width).copy()
    values[2, 0] = 0.25  # vertex 2 gets less red
    blob[offset:offset + values.nbytes] = values.astype("<f4").tobytes()
    g.set_binary_blob(bytes(blob))
    report = merge_into(doc, load_gltf(b"".join(g.save_to_bytes())))
    assert report.counts["objects"] == 1 and not report.losses, report.losses
    merged = mesh.children[1]["values"]
    expected = colours.copy()
    expected[2, 0] = 0.25
    assert np.array_equal(merged, expected)  # green and blue of vertex 2, and every other vertex: the file's bits
    assert np.array_equal(mesh.children[0]["values"], mesh["points"][:, :2])  # the UVs were not touched
