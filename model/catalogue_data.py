"""Declarations of every 3DMF object type (format digest §4 and the seed).

One entry per type: text name, 4cc, category, layouts (field notation of
:func:`threedmf.model.catalogue.parse_field`), aliases, and the editing rule
book: where the type may stand (``placement``, by category unless a type says
otherwise), its allowed children and, for groups, the kinds of their members
(applied by :mod:`threedmf.model.rules`).  Stored bounding boxes are declared
with ``boxes`` so edits keep them true.
Layouts are listed most preferred first; a reader keeps the first one that
consumes an object's data exactly, so newer (1.5+) forms come before 1.0 forms
and the zero-size "default" form comes last.
"""
from __future__ import annotations

from .catalogue import BoxSpec, Catalogue, ObjectType, fourcc, parse_layout as L, signed32

QUADRIC = "orientation:Vector3D=1,0,0 majorRadius:Vector3D=0,1,0 minorRadius:Vector3D=0,0,1 origin:Point3D=0,0,0"
UV4 = "uMin:Float32=0 uMax:Float32=1 vMin:Float32=0 vMax:Float32=1"
DISKLIKE = "majorRadius:Vector3D=1,0,0 minorRadius:Vector3D=0,1,0 origin:Point3D=0,0,0"
SETLIST = "nObjects:Uns32 packing:Enum{{Packing}}=Exclude nIndices:Uns32 indices:{idx}[nIndices]"
GEOMETRY_CHILDREN = ("AttributeSet",)
# a display group's state and bounding box sit inside its BeginGroup, after the group object (§4.2)
DISPLAY_GROUP_CHILDREN = ("DisplayGroupState", "DisplayGroupBBox")
ELEMENT_CHILDREN = ("Apple Computer, Inc.:NameElement", "Apple Computer, Inc.:URLElement")


#: Where a category's types may stand unless a type says otherwise (see catalogue.PLACEMENTS; rules in §1.4-§1.5, §4).
PLACEMENT_BY_CATEGORY = {
    "structure": "structure",  # header, TOC, Container, BeginGroup/EndGroup, Type, Reference as a type (§4.1)
    "unknown": "verbatim",  # UnknownText / UnknownBinary carriers (§1.9)
    "group": "free", "geometry": "free", "style": "free", "transform": "free", "shader": "free",
    "light": "free", "camera": "free", "texture": "free",
    "group-state": "attached",  # inside the BeginGroup of a display group only (§4.2)
    "geometry-part": "attached", "light-part": "attached", "camera-part": "attached", "shader-part": "attached",
    "attribute": "attached",  # children of an AttributeSet (§4.5)
    "attribute-set": "attached",  # cap sets and set lists belong to their geometry (§4.6); AttributeSet itself is free
    "renderer": "attached", "view": "attached",  # ViewHints children (§4.12, §4.13); ViewHints itself is free
    "string": "member",  # InfoGroup members and NameElement/URLElement children (§4.14)
    "element": "decoration",  # custom elements decorate any object (§1.8, §4.14)
}

#: What display groups hold: "drawable objects" (§4.2; OrderedDisplayGroup's list: transforms, styles, attribute
#: sets, shaders, geometry, groups).  A plain element set (Set) is a member whose elements apply to the group (§1.5).
DRAWABLES = ("geometry", "group", "transform", "style", "shader", "AttributeSet", "Set")
DRAWABLES_TEXT = "drawables only: geometry, groups, transforms, styles, shaders and attribute sets"


def T(name: str, tag: str | None, category: str, *layouts, aliases=(), alt=(), children=(), custom=False,
      structural=False, note="", default_layout=None, placement=None, members=(), members_text="", boxes=(), state=None) -> ObjectType:
    return ObjectType(
        name=name,
        code=fourcc(tag) if tag else None,
        category=category,
        layouts=tuple(layouts),
        aliases=tuple(aliases),
        alt_codes=tuple(fourcc(a) for a in alt),
        children=tuple(children),
        custom=custom,
        structural=structural,
        note=note,
        default_layout=default_layout,
        placement=placement or PLACEMENT_BY_CATEGORY[category],
        members=tuple(members),
        members_text=members_text,
        boxes=tuple(boxes),
        state=state,
    )


def setlist_layouts():
    """Set lists: Uns32 indices in practice; 16/8-bit forms only when the size demands it (§3.7)."""
    return (
        L("uns32", SETLIST.format(idx="Uns32")),
        L("uns16", SETLIST.format(idx="Uns16"), note="variable-width Uns, 16-bit"),
        L("uns8", SETLIST.format(idx="Uns8"), note="variable-width Uns, 8-bit"),
    )


def _types() -> list[ObjectType]:
    empty = L("empty", "")
    quadric = (QUADRIC + " " + UV4)
    types = [
        # ---- file structure (§4.1) ----
        T("3DMetafile", "3DMF", "structure", L("header", "majorVersion:Uns16=1 minorVersion:Uns16=6 flags:Flags{MetafileFlags} tocLocation:Uns64"), structural=True),
        T("TableOfContents", "toc ", "structure",
          L("toc", "nextTOC:Uns64 refSeed:Uns32 typeSeed:Int32 tocEntryType:Uns32 tocEntrySize:Uns32 nEntries:Uns32"), structural=True),
        T("Type", "type", "structure", L("type", "typeID:Int32 name:String")),
        T("Reference", "rfrn", "structure", L("reference", "refID:Uns32"), structural=True),
        T("Container", "cntr", "structure", structural=True),
        T("BeginGroup", "bgng", "structure", structural=True),
        T("EndGroup", "endg", "structure", empty, structural=True),
        T("UnknownText", "uktx", "unknown", L("uktx", "typeName:String contents:String")),
        T("UnknownBinary", "ukbn", "unknown", L("ukbn", "objectType:Int32 objectSize:Uns32 byteOrder:Enum{Endian} objectData:RawData[objectSize]")),
        T("MacintoshPath", "alis", "structure", L("path", "pathName:String")),
        T("UnixPath", "unix", "structure", L("path", "pathName:String")),
        T("Set", "set ", "structure", empty, note="Quesa plain element set", placement="free"),
        # ---- groups (§4.2) ----
        T("Group", "grup", "group", empty, alt=("grop",), members=("*",), members_text="any free-standing object"),
        T("DisplayGroup", "dspg", "group", empty, aliases=("Display Group",), children=DISPLAY_GROUP_CHILDREN,
          members=DRAWABLES, members_text=DRAWABLES_TEXT),
        T("OrderedDisplayGroup", "ordg", "group", empty, children=DISPLAY_GROUP_CHILDREN, members=DRAWABLES, members_text=DRAWABLES_TEXT),
        T("IOProxyDisplayGroup", "iopx", "group", empty, children=DISPLAY_GROUP_CHILDREN, members=DRAWABLES, members_text=DRAWABLES_TEXT),
        T("LightGroup", "lghg", "group", empty, members=("light",), members_text="lights only"),
        T("InfoGroup", "info", "group", empty, members=("string",), members_text="strings only (CString, Unicode)"),
        T("DisplayGroupState", "dgst", "group-state", L("state", "traversal:Flags{DisplayGroupState}=None")),
        T("DisplayGroupBBox", "dgbb", "group-state", L("bbox", "min:Point3D max:Point3D")),
        # ---- geometry (§4.3) ----
        T("Box", "box ", "geometry", L("full", "orientation:Vector3D=1,0,0 majorAxis:Vector3D=0,1,0 minorAxis:Vector3D=0,0,1 origin:Point3D=0,0,0"),
          L("default", ""), children=("FaceAttributeSetList",) + GEOMETRY_CHILDREN),
        T("Cone", "cone", "geometry", L("full", quadric), L("1.0", QUADRIC), L("default", ""),
          children=("Caps", "FaceCapAttributeSet", "BottomCapAttributeSet", "InteriorCapAttributeSet") + GEOMETRY_CHILDREN),
        T("Cylinder", "cyln", "geometry", L("full", quadric), L("1.0", QUADRIC), L("default", ""),
          aliases=("Cylindner",),
          children=("Caps", "TopCapAttributeSet", "BottomCapAttributeSet", "FaceCapAttributeSet", "InteriorCapAttributeSet") + GEOMETRY_CHILDREN),
        T("Disk", "disk", "geometry", L("full", DISKLIKE + " " + UV4), L("1.0", DISKLIKE), L("default", ""), children=GEOMETRY_CHILDREN),
        T("Ellipse", "elps", "geometry", L("full", DISKLIKE + " uMin:Float32=0 uMax:Float32=1"), L("1.0", DISKLIKE), L("default", ""), children=GEOMETRY_CHILDREN),
        T("Ellipsoid", "elpd", "geometry", L("full", quadric), L("1.0", QUADRIC), L("default", ""),
          children=("Caps", "InteriorCapAttributeSet") + GEOMETRY_CHILDREN),
        T("Torus", "tors", "geometry", L("full", QUADRIC + " ratio:Float32=1 " + UV4), L("1.0", QUADRIC + " ratio:Float32=1"), L("default", ""),
          children=("Caps", "InteriorCapAttributeSet") + GEOMETRY_CHILDREN),
        T("Point", "pnt ", "geometry", L("full", "point:Point3D=0,0,0"), L("default", ""), children=GEOMETRY_CHILDREN),
        T("Line", "line", "geometry", L("full", "vertices:Point3D[2]"), children=("VertexAttributeSetList",) + GEOMETRY_CHILDREN),
        T("Triangle", "trng", "geometry", L("full", "vertices:Point3D[3]"), children=("VertexAttributeSetList",) + GEOMETRY_CHILDREN),
        T("Polygon", "plyg", "geometry", L("full", "nVertices:Uns32 vertices:Point3D[nVertices]"), children=("VertexAttributeSetList",) + GEOMETRY_CHILDREN),
        T("PolyLine", "plyl", "geometry", L("full", "nVertices:Uns32 vertices:Point3D[nVertices]"),
          children=("VertexAttributeSetList", "GeometryAttributeSetList") + GEOMETRY_CHILDREN),
        T("GeneralPolygon", "gpgn", "geometry", L("full", "nContours:Uns32 contours:Ragged[nContours]<Contours>"),
          children=("VertexAttributeSetList", "GeneralPolygonHint") + GEOMETRY_CHILDREN),
        T("TriGrid", "trig", "geometry", L("full", "numRows:Uns32 numColumns:Uns32 vertices:Point3D[numRows*numColumns]"),
          children=("FaceAttributeSetList", "VertexAttributeSetList") + GEOMETRY_CHILDREN),
        T("Mesh", "mesh", "geometry",
          L("full", "nVertices:Uns32 vertices:Point3D[nVertices] nFaces:Uns32 nContours:Uns32 faces:Ragged[nFaces+nContours]<MeshFaces>"),
          children=("FaceAttributeSetList", "VertexAttributeSetList", "MeshCorners", "MeshEdges") + GEOMETRY_CHILDREN),
        T("TriMesh", "tmsh", "geometry",
          L("full", "numTriangles:Uns32 numTriangleAttributeTypes:Uns32 numEdges:Uns32 numEdgeAttributeTypes:Uns32 "
                    "numPoints:Uns32 numVertexAttributeTypes:Uns32 triangles:TriangleIndices[numTriangles]<numPoints> "
                    "edges:TriMeshEdges[numEdges]<numPoints,numTriangles> points:Point3D[numPoints] "
                    "bBoxMin:Point3D bBoxMax:Point3D bBoxEmpty:Boolean=True"),
          children=("AttributeArray",) + GEOMETRY_CHILDREN, boxes=(BoxSpec("points", "bBoxMin", "bBoxMax", "bBoxEmpty"),)),
        T("Polyhedron", "plhd", "geometry",
          L("full", "numVertices:Uns32 numEdges:Uns32 numTriangles:Uns32 vertices:Point3D[numVertices] "
                    "edges:Uns32x4[numEdges] triangles:Uns32x4[numTriangles]"),
          children=GEOMETRY_CHILDREN, note="triangles: v0 v1 v2 edgeFlags (Edge01 1, Edge12 2, Edge20 4)"),
        T("NURBCurve", "nrbc", "geometry", L("full", "order:Uns32 nPoints:Uns32 points:RationalPoint4D[nPoints] knots:Float32[order+nPoints]"),
          children=GEOMETRY_CHILDREN),
        T("NURBPatch", "nrbp", "geometry",
          L("full", "uOrder:Uns32 vOrder:Uns32 numRows:Uns32 numColumns:Uns32 points:RationalPoint4D[numRows*numColumns] "
                    "uKnots:Float32[uOrder+numColumns] vKnots:Float32[vOrder+numRows]"),
          children=("TrimCurves",) + GEOMETRY_CHILDREN),
        T("Marker", "mrkr", "geometry",
          L("full", "location:Point3D xOffset:Int32 yOffset:Int32 width:Uns32 height:Uns32 rowBytes:Uns32 bitOrder:Enum{Endian} image:RawData[rowBytes*height]"),
          L("1.0", "location:Point3D width:Uns32 height:Uns32 rowBytes:Uns32 xOffset:Int32 yOffset:Int32 image:RawData[rowBytes*height]"),
          children=GEOMETRY_CHILDREN),
        T("PixmapMarker", "mrkp", "geometry",
          L("full", "position:Point3D xOffset:Int32 yOffset:Int32 width:Uns32 height:Uns32 rowBytes:Uns32 pixelSize:Uns32=32 "
                    "pixelType:Enum{PixelType} bitOrder:Enum{Endian} byteOrder:Enum{Endian} image:RawData[rowBytes*height]"),
          children=GEOMETRY_CHILDREN),
        # ---- geometry sub-objects (§4.4) ----
        T("Caps", "caps", "geometry-part", L("caps", "caps:Flags{Caps}=None")),
        T("GeneralPolygonHint", "gplh", "geometry-part", L("hint", "shapeHint:Enum{GeneralPolygonHint}=Complex")),
        T("MeshCorners", "crnr", "geometry-part", L("corners", "nCorners:Uns32 corners:Ragged[nCorners]<Corners>"), children=("AttributeSet",)),
        T("MeshEdges", "edge", "geometry-part", L("edges", "nEdges:Uns32 edges:IndexPair[nEdges]"), children=("AttributeSet",)),
        T("AttributeArray", "atar", "geometry-part",
          L("array", "attributeType:Int32 reserved:Uns32 positionOfArray:Uns32 positionInArray:Uns32 useArrayFlag:Uns32 values:AttributeValues[_elements]"),
          children=("TextureShader",), note="values sized by the parent TriMesh; a Reference child follows its target's rule"),
        T("TrimCurves", "trmc", "geometry-part", empty, children=("NURBCurve2D",)),
        T("NURBCurve2D", "nb2c", "geometry-part", L("full", "order:Uns32 nPoints:Uns32 points:RationalPoint3D[nPoints] knots:Float32[order+nPoints]")),
        # ---- attributes (§4.5) ----
        T("SurfaceUV", "sruv", "attribute", L("value", "uv:Param2D=0,0")),
        T("ShadingUV", "shuv", "attribute", L("value", "uv:Param2D=0,0")),
        T("Normal", "nrml", "attribute", L("value", "normal:Vector3D=0,0,1")),
        T("AmbientCoefficient", "camb", "attribute", L("value", "ambientCoefficient:Float32=1")),
        T("DiffuseColor", "kdif", "attribute", L("value", "diffuseColor:ColorRGB=1,1,1")),
        T("SpecularColor", "kspc", "attribute", L("value", "specularColor:ColorRGB=0.5,0.5,0.5")),
        T("SpecularControl", "cspc", "attribute", L("value", "specularControl:Float32=4")),
        T("TransparencyColor", "kxpr", "attribute", L("value", "transparency:ColorRGB=1,1,1")),
        T("SurfaceTangent", "srtn", "attribute", L("value", "uTangent:Vector3D=1,0,0 vTangent:Vector3D=0,1,0")),
        T("HighlightState", "hlst", "attribute", L("value", "highlighted:Boolean=False")),
        T("Quesa:EmissiveColor", "kemi", "attribute", L("value", "emissiveColor:ColorRGB=0,0,0"), aliases=("EmissiveColor",)),
        T("Quesa:Metallic", "kmet", "attribute", L("value", "metallic:Float32=0"), aliases=("Metallic",)),
        T("InteractiveCSGId", "csgi", "attribute", L("value", "csgID:Uns32")),
        # ---- attribute sets and set lists (§4.6) ----
        T("AttributeSet", "attr", "attribute-set", empty, placement="free",
          children=("SurfaceUV", "ShadingUV", "Normal", "AmbientCoefficient", "DiffuseColor", "SpecularColor", "SpecularControl",
                    "TransparencyColor", "SurfaceTangent", "HighlightState", "Quesa:EmissiveColor", "Quesa:Metallic",
                    "InteractiveCSGId", "TextureShader") + ELEMENT_CHILDREN),
        T("TopCapAttributeSet", "tcas", "attribute-set", empty, children=("AttributeSet",)),
        T("BottomCapAttributeSet", "bcas", "attribute-set", empty, children=("AttributeSet",)),
        T("FaceCapAttributeSet", "fcas", "attribute-set", empty, children=("AttributeSet",)),
        T("InteriorCapAttributeSet", "icas", "attribute-set", empty, children=("AttributeSet",)),
        T("FaceAttributeSetList", "fasl", "attribute-set", *setlist_layouts(), children=("AttributeSet",)),
        T("VertexAttributeSetList", "vasl", "attribute-set", *setlist_layouts(), children=("AttributeSet",)),
        T("GeometryAttributeSetList", "gasl", "attribute-set", *setlist_layouts(), children=("AttributeSet",)),
        # ---- styles (§4.7) ----
        T("BackfacingStyle", "bckf", "style", L("style", "backfacing:Enum{Backfacing}=Both"), state="backfacing"),
        T("InterpolationStyle", "intp", "style", L("style", "interpolation:Enum{Interpolation}=Vertex"), state="interpolation"),
        T("FillStyle", "fist", "style", L("style", "fill:Enum{Fill}=Filled"), state="fill"),
        T("HighlightStyle", "high", "style", empty, state="highlight", children=("AttributeSet",)),
        T("SubdivisionStyle", "sbdv", "style",
          L("constant", "method:Enum{SubdivisionMethod}=Constant c1:Uns32=10 c2:Uns32=10", when="method == 0"),
          L("space", "method:Enum{SubdivisionMethod}=ScreenSpace c1:Float32=20", when="method != 0"),
          default_layout="space", state="subdivision"),
        T("OrientationStyle", "ofdr", "style", L("style", "orientation:Enum{Orientation}=CounterClockwise"), alt=("ornt",), state="orientation"),
        T("ReceiveShadowsStyle", "rcsh", "style", L("style", "receiveShadows:Boolean=True"), aliases=("ReceiveShadows",), state="receive_shadows"),
        T("CastShadowsStyle", "cash", "style", L("style", "castShadows:Boolean=True"), state="cast_shadows"),
        T("PickIDStyle", "pkid", "style", L("style", "id:Uns32"), state="pick_id"),
        T("PickPartsStyle", "pkpt", "style", L("style", "parts:Flags{PickParts}=Object"), state="pick_parts"),
        T("AntiAliasStyle", "anti", "style", L("style", "state:Switch=Off mode:Flags{AntiAliasMode}=Edges quality:Float32=1")),
        T("FogStyle", "fogg", "style",
          L("style", "state:Switch=Off mode:Enum{FogMode}=Linear fogStart:Float32=1 fogEnd:Float32=1000 density:Float32=0.5 color:ColorARGB=1,1,1,1")),
        T("LineWidthStyle", "lnwd", "style", L("style", "width:Float32=1")),
        T("DepthRangeStyle", "dpra", "style", L("style", "near:Float32=0 far:Float32=1")),
        T("WriteSwitchStyle", "wrsw", "style", L("style", "mask:Flags{WriteSwitch}=3")),
        # ---- transforms (§4.8) ----
        T("Translate", "trns", "transform", L("value", "translate:Vector3D=0,0,0"), aliases=("TranslateTransform",)),
        T("Scale", "scal", "transform", L("value", "scale:Vector3D=1,1,1"), aliases=("ScaleTransform",)),
        T("Matrix", "mtrx", "transform", L("value", "matrix:Matrix4x4=1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1"), aliases=("MatrixTransform",)),
        T("Rotate", "rott", "transform", L("value", "axis:Enum{Axis}=X radians:Float32=0"), aliases=("RotateTransform",)),
        T("RotateAboutPoint", "rtap", "transform", L("value", "axis:Enum{Axis}=X radians:Float32=0 origin:Point3D=0,0,0")),
        T("RotateAboutAxis", "rtaa", "transform", L("value", "origin:Point3D=0,0,0 orientation:Vector3D=0,0,1 radians:Float32=0")),
        T("Quaternion", "qtrn", "transform", L("value", "quaternion:Quaternion=1,0,0,0"), aliases=("QuaternionTransform",)),
        T("Reset", "rset", "transform", empty),
        T("ShaderTransform", "sdxf", "transform", L("value", "matrix:Matrix4x4=1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1"), placement="attached"),
        T("ShaderUVTransform", "sduv", "transform", L("value", "matrix:Matrix3x3=1,0,0,0,1,0,0,0,1"), placement="attached"),
        T("Quesa:Transform:Camera:Rasterize", "rast", "transform", empty, aliases=("RasterizeCameraTransform",)),
        # ---- lights (§4.9) ----
        T("LightData", "lght", "light-part", L("value", "isOn:Boolean=True brightness:Float32=1 color:ColorRGB=1,1,1"),
          aliases=("Light",), alt=("lida",)),
        T("AmbientLight", "ambn", "light", empty, children=("LightData",)),
        T("DirectionalLight", "drct", "light", L("value", "direction:Vector3D=0,0,-1 castsShadows:Boolean=False"), children=("LightData",)),
        T("PointLight", "pntl", "light",
          L("enum", "location:Point3D=0,0,0 attenuation:Enum{Attenuation}=None castsShadows:Boolean=False"),
          L("floats", "location:Point3D=0,0,0 attenuationC0:Float32=1 attenuationC1:Float32=0 attenuationC2:Float32=0 castsShadows:Boolean=False"),
          children=("LightData",)),
        T("SpotLight", "spot", "light",
          L("enum", "location:Point3D=0,0,0 orientation:Vector3D=0,0,-1 castsShadows:Boolean=False attenuation:Enum{Attenuation}=None "
                    "hotAngle:Float32=0.2 outerAngle:Float32=0.4 fallOff:Enum{FallOff}=None"),
          L("floats", "location:Point3D=0,0,0 orientation:Vector3D=0,0,-1 castsShadows:Boolean=False attenuationC0:Float32=1 "
                      "attenuationC1:Float32=0 attenuationC2:Float32=0 hotAngle:Float32=0.2 outerAngle:Float32=0.4 fallOff:Enum{FallOff}=None"),
          children=("LightData",)),
        # ---- cameras (§4.10) ----
        T("CameraPlacement", "cmpl", "camera-part", L("value", "location:Point3D=0,0,1 pointOfInterest:Point3D=0,0,0 upVector:Vector3D=0,1,0")),
        T("CameraRange", "cmrg", "camera-part", L("value", "hither:Float32=0.1 yon:Float32=1000")),
        T("CameraViewPort", "cmvp", "camera-part", L("value", "origin:Point2D=-1,1 width:Float32=2 height:Float32=2")),
        T("OrthographicCamera", "orth", "camera", L("value", "left:Float32=-1 top:Float32=1 right:Float32=1 bottom:Float32=-1"),
          children=("CameraPlacement", "CameraRange", "CameraViewPort")),
        T("ViewPlaneCamera", "vwpl", "camera",
          L("value", "viewPlane:Float32=1 halfWidthAtViewPlane:Float32=1 halfHeightAtViewPlane:Float32=1 centerXOnViewPlane:Float32=0 centerYOnViewPlane:Float32=0"),
          children=("CameraPlacement", "CameraRange", "CameraViewPort")),
        T("ViewAngleAspectCamera", "vana", "camera", L("value", "fieldOfView:Float32=0.7853982 aspectRatioXtoY:Float32=1"),
          children=("CameraPlacement", "CameraRange", "CameraViewPort")),
        T("AllSeeingCamera", "alse", "camera", empty, children=("CameraPlacement", "CameraRange", "CameraViewPort")),
        # ---- shaders and textures (§4.11) ----
        T("Shader", "shdr", "shader-part", L("value", "uBoundary:Enum{ShaderBoundary}=Wrap vBoundary:Enum{ShaderBoundary}=Wrap"), aliases=("ShaderData",)),
        T("TextureShader", "txsu", "shader", empty,
          children=("Shader", "ShaderUVTransform", "ShaderTransform", "PixmapTexture", "MipmapTexture", "CompressedPixmapTexture")),
        T("PixmapTexture", "txpm", "texture",
          L("value", "width:Uns32 height:Uns32 rowBytes:Uns32 pixelSize:Uns32=32 pixelType:Enum{PixelType}=RGB32 "
                     "bitOrder:Enum{Endian} byteOrder:Enum{Endian} image:RawData[rowBytes*height]")),
        T("MipmapTexture", "txmm", "texture",
          L("value", "useMipmapping:Boolean=False pixelType:Enum{PixelType}=RGB32 bitOrder:Enum{Endian} byteOrder:Enum{Endian} "
                     "width:Uns32 height:Uns32 rowBytes:Uns32 offset:Uns32 image:RawData[rowBytes*height]")),
        T("CompressedPixmapTexture", "txcp", "texture", note="layout unknown; always kept verbatim"),
        T("PhongIllumination", "phil", "shader", empty),
        T("LambertIllumination", "lmil", "shader", empty),
        T("NULLIllumination", "nuil", "shader", empty),
        T("NondirectionalIllumination", "ndil", "shader", empty),
        # ---- renderers (§4.12) ----
        T("WireFrame", "wrfr", "renderer", empty),
        T("InteractiveRenderer", "ctwn", "renderer", empty),
        T("GenericRenderer", "gnrr", "renderer", empty),
        T("ZBuffer", "zbuf", "renderer", empty),
        # ---- view hints (§4.13) ----
        T("ViewHints", "vwhn", "view", empty, placement="free",
          children=("WireFrame", "InteractiveRenderer", "GenericRenderer", "ZBuffer", "OrthographicCamera", "ViewPlaneCamera",
                    "ViewAngleAspectCamera", "AllSeeingCamera", "AmbientLight", "DirectionalLight", "PointLight", "SpotLight",
                    "LightGroup", "AttributeSet", "ImageDimensions", "ImageMask", "ImageClearColor")),
        T("ImageDimensions", "imdm", "view", L("value", "width:Uns32=800 height:Uns32=600")),
        T("ImageMask", "immk", "view",
          L("1.0", "width:Uns32 height:Uns32 rowBytes:Uns32 image:RawData[rowBytes*height]"),
          L("bitorder", "width:Uns32 height:Uns32 rowBytes:Uns32 bitOrder:Enum{Endian} image:RawData[rowBytes*height]")),
        T("ImageClearColor", "imcc", "view", L("argb", "color:ColorARGB=1,0,0,0"), L("rgb", "color:ColorRGB=0,0,0")),
        # ---- strings and custom elements (§4.14) ----
        T("CString", "strc", "string", L("value", "string:String")),
        T("Unicode", "uncd", "string", L("value", "length:Uns32 data:RawData[length]")),
        T("Apple Computer, Inc.:NameElement", None, "element", empty, aliases=("NameElement",), custom=True, children=("CString",)),
        T("Apple Computer, Inc.:URLElement", None, "element", L("value", "url:String options:Uns32"), aliases=("URLElement",), custom=True,
          children=("CString",)),
        T("Quesa:ShininessElement", None, "element", empty, custom=True, children=("PixmapTexture", "MipmapTexture")),
        T("Quesa:NormalMapElement", None, "element", empty, custom=True, children=("PixmapTexture", "MipmapTexture")),
        T("Quesa:EmissiveMapElement", None, "element", empty, custom=True, children=("PixmapTexture", "MipmapTexture")),
        T("Quesa:MetalRoughMapElement", None, "element", empty, custom=True, children=("PixmapTexture", "MipmapTexture")),
        T("Quesa:TriangleStripElement", None, "element", L("value", "count:Uns32 indices:Uns32[count]"), custom=True),
        T("Quesa:AlphaTestElement", None, "element", L("value", "threshold:Float32=0.5"), custom=True),
    ]
    return types


CATALOGUE = Catalogue(_types())

#: Conventional custom type codes (Quesa's), used when a writer must declare a known custom type.
CUSTOM_CODES = {
    "Apple Computer, Inc.:NameElement": signed32(0xF0656E61),
    "Apple Computer, Inc.:URLElement": signed32(0xF0657572),
    "Quesa:ShininessElement": signed32(0xF065736D),
    "Quesa:NormalMapElement": signed32(0xF0656E6D),
    "Quesa:EmissiveMapElement": signed32(0xF065656D),
    "Quesa:MetalRoughMapElement": signed32(0xF0656D72),
}

#: TriMesh AttributeArray attribute type numbers -> (attribute type name, components).
ATTRIBUTE_ARRAY_TYPES = {
    1: ("SurfaceUV", 2), 2: ("ShadingUV", 2), 3: ("Normal", 3), 4: ("AmbientCoefficient", 1),
    5: ("DiffuseColor", 3), 6: ("SpecularColor", 3), 7: ("SpecularControl", 1), 8: ("TransparencyColor", 3),
    9: ("SurfaceTangent", 6), 10: ("HighlightState", 1), 11: ("TextureShader", 0), 12: ("Quesa:EmissiveColor", 3),
    13: ("Quesa:Metallic", 1),
}
