"""A small stage in which a material input, a mesh's points, a light and the camera are animated, beside
static materials (one textured, one with warnings), a material reading an animated input outside
itself, a static mesh and a static subdivision surface whose default level follows the camera; a rig in
which shapes, lights and a camera move only through an animated ancestor, beside a subtree that resets
the transform stack under it, a static one and a prim whose visibility is animated; and
`scene_differences`, which compares two converted Scenes array for array, bit for bit."""

from __future__ import annotations

import dataclasses

import numpy as np

from tracer.image import write_display

ANIMATED = '''#usda 1.0
(
    upAxis = "Y"
    metersPerUnit = 1
    startTimeCode = 1
    endTimeCode = 3
)
def Scope "Looks"
{
    def Material "Anim"
    {
        token outputs:surface.connect = </Looks/Anim/Surface.outputs:surface>
        def Shader "Surface"
        {
            uniform token info:id = "UsdPreviewSurface"
            color3f inputs:diffuseColor.timeSamples = {1: (0.8, 0.1, 0.1), 3: (0.1, 0.1, 0.8)}
            token outputs:surface
        }
    }
    def Material "Still"
    {
        token outputs:surface.connect = </Looks/Still/Surface.outputs:surface>
        def Shader "Surface"
        {
            uniform token info:id = "UsdPreviewSurface"
            color3f inputs:diffuseColor = (0.2, 0.7, 0.2)
            float inputs:roughness = 1.5
            float inputs:clearcoat = 0.5
            token outputs:surface
        }
    }
    def Material "Linked"
    {
        token outputs:surface.connect = </Looks/Linked/Surface.outputs:surface>
        def Shader "Surface"
        {
            uniform token info:id = "UsdPreviewSurface"
            color3f inputs:diffuseColor.connect = </Controls.inputs:tint>
            token outputs:surface
        }
    }
    def Material "Tex"
    {
        token outputs:surface.connect = </Looks/Tex/Surface.outputs:surface>
        def Shader "Surface"
        {
            uniform token info:id = "UsdPreviewSurface"
            color3f inputs:diffuseColor.connect = </Looks/Tex/File.outputs:rgb>
            token outputs:surface
        }
        def Shader "File"
        {
            uniform token info:id = "UsdUVTexture"
            asset inputs:file = @./tex.png@
            float2 inputs:st.connect = </Looks/Tex/St.outputs:result>
            float3 outputs:rgb
        }
        def Shader "St"
        {
            uniform token info:id = "UsdPrimvarReader_float2"
            string inputs:varname = "st"
            float2 outputs:result
        }
    }
}
def NodeGraph "Controls"
{
    color3f inputs:tint.timeSamples = {1: (0.9, 0.9, 0.1), 3: (0.1, 0.9, 0.9)}
}
def Xform "World"
{
    def Mesh "Wave" (prepend apiSchemas = ["MaterialBindingAPI"])
    {
        rel material:binding = </Looks/Anim>
        int[] faceVertexCounts = [4]
        int[] faceVertexIndices = [0, 1, 2, 3]
        point3f[] points.timeSamples = {1: [(-2, 0, 0), (2, 0, 0), (2, 2, 0), (-2, 2, 0)],
                                        3: [(-2, 0, 1), (2, 0, 1), (2, 3, 0), (-2, 3, 0)]}
    }
    def Mesh "Floor" (prepend apiSchemas = ["MaterialBindingAPI"])
    {
        rel material:binding = </Looks/Tex>
        uniform token subdivisionScheme = "none"
        int[] faceVertexCounts = [4]
        int[] faceVertexIndices = [0, 1, 2, 3]
        point3f[] points = [(-4, -1, -4), (4, -1, -4), (4, -1, 4), (-4, -1, 4)]
        texCoord2f[] primvars:st = [(0, 0), (1, 0), (1, 1), (0, 1)] (interpolation = "vertex")
    }
    def Mesh "Cushion" (prepend apiSchemas = ["MaterialBindingAPI"])
    {
        rel material:binding = </Looks/Still>
        int[] faceVertexCounts = [4]
        int[] faceVertexIndices = [0, 1, 2, 3]
        point3f[] points = [(-0.066, 1, -3), (0.066, 1, -3), (0.066, 1.132, -3), (-0.066, 1.132, -3)]
    }
    def Sphere "Ball" (prepend apiSchemas = ["MaterialBindingAPI"])
    {
        rel material:binding = </Looks/Still>
        double radius = 0.5
        double3 xformOp:translate = (1, 0.5, 1)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
    def Cube "Box" (prepend apiSchemas = ["MaterialBindingAPI"])
    {
        rel material:binding = </Looks/Linked>
        double size = 0.8
        double3 xformOp:translate = (-1, 0.4, 1)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
}
def SphereLight "Lamp"
{
    float inputs:intensity.timeSamples = {1: 50, 3: 20}
    float inputs:radius = 0.2
    double3 xformOp:translate = (0, 4, 3)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def Camera "Camera"
{
    double3 xformOp:translate.timeSamples = {1: (0, 1, 10), 3: (1, 1.5, 9)}
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
'''


RIGGED = '''#usda 1.0
(
    upAxis = "Y"
    metersPerUnit = 1
    startTimeCode = 1
    endTimeCode = 3
)
def Xform "Rig"
{
    float xformOp:rotateY.timeSamples = {1: 0, 3: 90}
    uniform token[] xformOpOrder = ["xformOp:rotateY"]
    def Xform "Arm"
    {
        double3 xformOp:translate = (2, 0, 0)
        uniform token[] xformOpOrder = ["xformOp:translate"]
        def Sphere "Ball"
        {
            double radius = 0.5
        }
        def SphereLight "Lamp"
        {
            float inputs:intensity = 30
            float inputs:radius = 0.1
            double3 xformOp:translate = (0, 2, 0)
            uniform token[] xformOpOrder = ["xformOp:translate"]
        }
        def RectLight "Panel"
        {
            float inputs:width = 0.5
            float inputs:height = 0.25
            float inputs:intensity = 4
            double3 xformOp:translate = (0, 3, 0)
            float xformOp:rotateX = -90
            uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateX"]
        }
        def Camera "Cam"
        {
            float focalLength.timeSamples = {1: 35, 3: 50}
            double3 xformOp:translate = (0, 1, 6)
            uniform token[] xformOpOrder = ["xformOp:translate"]
        }
    }
    def Xform "Anchor"
    {
        double3 xformOp:translate = (0, 3, 0)
        uniform token[] xformOpOrder = ["!resetXformStack!", "xformOp:translate"]
        def Sphere "Pinned"
        {
            double radius = 0.3
        }
        def DistantLight "Sun"
        {
            float inputs:intensity = 1.5
            float xformOp:rotateX = -50
            uniform token[] xformOpOrder = ["xformOp:rotateX"]
        }
    }
}
def Xform "Still"
{
    double3 xformOp:translate = (0, 0, -3)
    uniform token[] xformOpOrder = ["xformOp:translate"]
    def Cube "Box"
    {
        double size = 1
    }
    def DiskLight "Disk"
    {
        float inputs:radius = 0.5
        float inputs:intensity = 5
        float inputs:diffuse = 0.5
        double3 xformOp:translate = (0, 2, 0)
        float xformOp:rotateX = -90
        uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateX"]
    }
    def Camera "StillCam"
    {
        float fStop = -1
        double3 xformOp:translate = (0, 1, 11)
        uniform token[] xformOpOrder = ["xformOp:translate"]
    }
}
def DomeLight "Sky"
{
    float inputs:intensity = 0.3
}
def Scope "Looks"
{
    def Material "Red"
    {
        token outputs:surface.connect = </Looks/Red/Surface.outputs:surface>
        def Shader "Surface"
        {
            uniform token info:id = "UsdPreviewSurface"
            color3f inputs:diffuseColor = (0.8, 0.1, 0.1)
            token outputs:surface
        }
    }
    def Material "Blue"
    {
        token outputs:surface.connect = </Looks/Blue/Surface.outputs:surface>
        def Shader "Surface"
        {
            uniform token info:id = "UsdPreviewSurface"
            color3f inputs:diffuseColor = (0.1, 0.1, 0.8)
            token outputs:surface
        }
    }
}
def Mesh "Tiles" (prepend apiSchemas = ["MaterialBindingAPI"])
{
    rel material:binding = </Looks/Red>
    uniform token subdivisionScheme = "none"
    int[] faceVertexCounts = [4, 4]
    int[] faceVertexIndices = [0, 1, 4, 3, 1, 2, 5, 4]
    point3f[] points = [(-2, -1, -2), (0, -1, -2), (2, -1, -2), (-2, -1, 0), (0, -1, 0), (2, -1, 0)]
    def GeomSubset "Moving" (prepend apiSchemas = ["MaterialBindingAPI"])
    {
        uniform token elementType = "face"
        uniform token familyName = "materialBind"
        int[] indices.timeSamples = {1: [0], 3: [1, 7]}
        rel material:binding = </Looks/Blue>
    }
    def GeomSubset "Fixed" (prepend apiSchemas = ["MaterialBindingAPI"])
    {
        uniform token elementType = "face"
        uniform token familyName = "materialBind"
        int[] indices = [1, 9]
        rel material:binding = </Looks/Red>
    }
}
def Sphere "Blink"
{
    double radius = 0.2
    token visibility.timeSamples = {1: "inherited", 2: "invisible", 3: "inherited"}
}
'''

# One time sample and a different default: constant over the time codes, not at Default.
ONE_SAMPLE = '''#usda 1.0
(
    upAxis = "Y"
)
def Sphere "Ball"
{
    double3 xformOp:translate = (0, 0, 0)
    double3 xformOp:translate.timeSamples = {2: (1, 0, 0)}
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def SphereLight "Lamp"
{
    float inputs:intensity = 10
    float inputs:intensity.timeSamples = {2: 20}
    double3 xformOp:translate = (0, 4, 4)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def Camera "Camera"
{
    double3 xformOp:translate = (0, 1, 9)
    double3 xformOp:translate.timeSamples = {2: (0, 2, 9)}
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
'''


def write_stage(directory, name: str, text: str):
    """Write `text` as `name` in `directory`; the stage's path."""
    path = directory / name
    path.write_text(text)
    return path


def write_animated(directory) -> object:
    """Write the animated stage and its texture into `directory`; the stage's path."""
    ramp = np.zeros((4, 4, 3), dtype=np.uint8)
    ramp[..., 0] = np.arange(16, dtype=np.uint8).reshape(4, 4) * 16
    write_display(directory / "tex.png", ramp)
    return write_stage(directory, "animated.usda", ANIMATED)


def scene_differences(a, b, where: str = "scene") -> list[str]:
    """Where two converted scenes (or parts of them) differ: arrays by dtype, shape and bytes; other
    values by ==. Empty when they are the same, bit for bit."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        if type(a) is not type(b):
            return [f"{where}: {type(a).__name__} vs {type(b).__name__}"]
        return [d for f in dataclasses.fields(a)
                for d in scene_differences(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")]
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        same = a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
        return [] if same else [f"{where}: arrays differ"]
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if len(a) != len(b):
            return [f"{where}: {len(a)} vs {len(b)} items"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in scene_differences(x, y, f"{where}[{i}]")]
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return [f"{where}: keys differ"]
        return [d for k in a for d in scene_differences(a[k], b[k], f"{where}[{k!r}]")]
    return [] if a == b or (a != a and b != b) else [f"{where}: {a!r} vs {b!r}"]
