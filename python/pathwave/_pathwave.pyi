# Type stubs of the Rust extension module (python/src/*.rs); the docstrings are in the module.
import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, os.PathLike]
Vec3 = Tuple[float, float, float]
ImageLike = Union["Image", npt.ArrayLike, PathLike]

class SceneError(Exception):
    file: str
    element: Optional[str]
    why: str

class DeviceError(Exception): ...

class Camera:
    @staticmethod
    def look_at(
        origin: Vec3,
        target: Vec3,
        up: Optional[Vec3] = None,
        fov_y_degrees: float = 45.0,
    ) -> Camera: ...
    @property
    def name(self) -> Optional[str]: ...
    @property
    def position(self) -> Vec3: ...
    @property
    def forward(self) -> Vec3: ...
    @property
    def up(self) -> Vec3: ...
    @property
    def right(self) -> Vec3: ...
    @property
    def fov_y_degrees(self) -> float: ...

class Scene:
    camera: Union[Camera, int, str]
    @property
    def cameras(self) -> List[Camera]: ...
    @property
    def name(self) -> str: ...
    @property
    def file(self) -> str: ...
    @property
    def triangles(self) -> int: ...
    @property
    def bounds(self) -> Tuple[Vec3, Vec3]: ...
    @property
    def warnings(self) -> List[str]: ...

def load(path: PathLike) -> Scene: ...

class Image:
    @property
    def rgb(self) -> npt.NDArray[np.float32]: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    def aov(self, name: str) -> npt.NDArray[np.float32]: ...
    @property
    def aovs(self) -> List[str]: ...
    @property
    def variance(self) -> Optional[npt.NDArray[np.float32]]: ...
    @property
    def batches(self) -> Optional[int]: ...
    @property
    def stats(self) -> Optional[Dict[str, Any]]: ...
    @property
    def info(self) -> Optional[Dict[str, Any]]: ...
    @property
    def sums(self) -> Optional[npt.NDArray[np.uint64]]: ...
    @property
    def samples(self) -> Optional[Tuple[int, int]]: ...
    def save(self, path: PathLike, tonemap: str = "pbr-neutral", exposure: float = 0.0) -> None: ...
    def _repr_png_(self) -> bytes: ...
    def __array__(self, dtype: Any = None, copy: Optional[bool] = None) -> npt.NDArray[Any]: ...

class Renderer:
    camera: Optional[Union[Camera, int, str]]
    def __init__(
        self,
        scene: Scene,
        backend: str = "auto",
        device: Optional[Union[int, str]] = None,
    ) -> None: ...
    @property
    def backend(self) -> str: ...
    @property
    def device(self) -> Optional[str]: ...
    @property
    def fallback(self) -> Optional[str]: ...
    def render(
        self,
        *,
        integrator: str = "path",
        spp: int = 64,
        width: int = 256,
        height: int = 256,
        max_depth: int = 8,
        seed: int = 0,
        samples: Optional[Union[range, Tuple[int, int]]] = None,
        aovs: Optional[Sequence[str]] = None,
        environment: Optional[Union[float, PathLike]] = None,
        background: Optional[Union[float, Vec3]] = None,
        environment_scale: float = 1.0,
        environment_rotation: float = 0.0,
        camera: Optional[Union[Camera, int, str]] = None,
        sampler: str = "sobol",
        sampler_budget: Optional[int] = None,
        variance: bool = False,
        batches: int = 16,
        on_progress: Optional[Callable[[int, int], Optional[bool]]] = None,
    ) -> Image: ...

class Report:
    @property
    def passed(self) -> bool: ...
    @property
    def failures(self) -> List[str]: ...
    @property
    def mean_ratio(self) -> Tuple[float, float, float]: ...
    @property
    def mean_error(self) -> Tuple[float, str]: ...
    @property
    def block_error(self) -> Tuple[float, float, float]: ...
    @property
    def block_at(self) -> Tuple[Tuple[int, int], Tuple[int, int], Tuple[int, int]]: ...
    @property
    def worst_block(self) -> Tuple[float, str, Tuple[int, int]]: ...
    @property
    def relative_mse(self) -> Tuple[float, float, float]: ...
    @property
    def z_test(self) -> Optional[Dict[str, Any]]: ...
    def __bool__(self) -> bool: ...

def compare(
    candidate: ImageLike,
    reference: ImageLike,
    reference_variance: Optional[ImageLike] = None,
    *,
    max_mean_err: Optional[float] = None,
    max_block_err: Optional[float] = None,
    max_rel_mse: Optional[float] = None,
    alpha: float = 0.01,
    max_outside: Optional[float] = None,
    reference_batches: Optional[int] = None,
    candidate_variance: Optional[ImageLike] = None,
) -> Report: ...
def write_heatmap(
    candidate: ImageLike,
    reference: ImageLike,
    path: PathLike,
    reference_variance: Optional[ImageLike] = None,
    alpha: float = 0.01,
    candidate_variance: Optional[ImageLike] = None,
) -> Tuple[str, float]: ...
def save_array(image: ImageLike, path: PathLike) -> None: ...
def read(path: PathLike) -> Image: ...
def merge(parts: Sequence[Union[Image, PathLike]], output: Optional[PathLike] = None) -> Image: ...
def devices() -> List[Dict[str, Any]]: ...
