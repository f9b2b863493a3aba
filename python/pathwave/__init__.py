"""pathwave: path tracing, light tracing and bdpt of glTF 2.0 scenes, on the CPU or Vulkan.

    import pathwave
    scene = pathwave.load("scenes/cornell.gltf")
    r = pathwave.Renderer(scene)            # keeps the device, kernels and scene
    img = r.render(spp=64, width=256, height=256)
    img.rgb                                 # float32 (256, 256, 3), linear, row 0 at the top
    img.save("cornell.exr")                 # a part, as `pathwave render` writes it

`pathwave.render(path_or_scene, ...)` renders once; `pathwave.compare` and
`pathwave.testing.assert_images_match` judge an image against a reference with the
statistics of `pathwave diff`.
"""

import os as _os

from ._pathwave import (  # noqa: F401
    Camera,
    DeviceError,
    Image,
    Renderer,
    Report,
    Scene,
    SceneError,
    __version__,
    compare,
    devices,
    load,
    merge,
    read,
)

__all__ = [
    "Camera",
    "DeviceError",
    "Image",
    "Renderer",
    "Report",
    "Scene",
    "SceneError",
    "compare",
    "devices",
    "load",
    "merge",
    "read",
    "render",
]


def render(path_or_scene, *, backend="auto", device=None, **settings):
    """Renders a scene once and returns the `Image`.

    `path_or_scene` is a glTF file (`.gltf`, `.glb`) or a `Scene`; `backend` and `device` are
    `Renderer`'s, and every other keyword is `Renderer.render`'s (integrator, spp, width,
    height, max_depth, seed, samples, aovs, environment, background, camera, ...). To render
    a scene more than once, make a `Renderer`: it keeps the device, the compiled kernels and
    the uploaded scene between renders.
    """
    if isinstance(path_or_scene, (str, bytes, _os.PathLike)):
        scene = load(path_or_scene)
    elif isinstance(path_or_scene, Scene):
        scene = path_or_scene
    else:
        raise TypeError(
            "path_or_scene: give the path of a glTF file or a pathwave.Scene, not "
            f"{type(path_or_scene).__name__}"
        )
    return Renderer(scene, backend=backend, device=device).render(**settings)


from . import testing  # noqa: E402,F401  (pathwave.testing.assert_images_match)
