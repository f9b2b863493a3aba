from typing import Any, Union
import os

from ._pathwave import (
    Camera as Camera,
    DeviceError as DeviceError,
    Image as Image,
    Renderer as Renderer,
    Report as Report,
    Scene as Scene,
    SceneError as SceneError,
    __version__ as __version__,
    compare as compare,
    devices as devices,
    load as load,
    merge as merge,
    read as read,
)
from . import testing as testing

def render(
    path_or_scene: Union[str, os.PathLike, Scene],
    *,
    backend: str = "auto",
    device: Union[int, str, None] = None,
    **settings: Any,
) -> Image: ...
