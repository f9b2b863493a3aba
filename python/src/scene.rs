//! `pathwave.load` and `pathwave.Scene`: a glTF file as the renderer reads it, with its
//! camera settable.

use crate::camera::{file_cameras, Camera};
use crate::errors::{bad_arg, load_error};
use pyo3::prelude::*;
use std::path::PathBuf;

/// A loaded glTF 2.0 scene: its triangles, materials, lights and camera.
///
/// Set `camera` to a `Camera` (`Camera.look_at(...)`), or to the index or name of one of the
/// file's `cameras`. A `Renderer` takes a copy of the scene as it is when made.
#[pyclass(module = "pathwave")]
pub struct Scene {
    pub inner: pathwave::Scene,
    /// The glTF file as given.
    pub file: String,
    pub cameras: Vec<Camera>,
    /// Seconds the load took (the stats' `load_seconds`).
    pub load_seconds: f64,
}

/// Loads a glTF 2.0 scene (`.gltf` or `.glb`).
///
/// `variant`: the name of one of the file's `KHR_materials_variants` (`pathwave info FILE`
/// lists them); None renders the file's default materials. `time`: seconds into the file's
/// animations (0, the pose viewers show first, by default).
///
/// Raises `SceneError` (with `file`, `element` and `why`) where the file cannot be read or is
/// not a scene pathwave renders, and `ValueError` for a variant the file does not have (the
/// message lists those it has) or a time that is negative or not a finite number.
#[pyfunction]
#[pyo3(signature = (path, *, variant=None, time=0.0))]
pub fn load(py: Python<'_>, path: PathBuf, variant: Option<String>, time: f64) -> PyResult<Scene> {
    let file = path.display().to_string();
    let t = std::time::Instant::now();
    let options = pathwave::scene::LoadOptions {
        variant,
        time: time as f32,
    };
    let (inner, cameras) = py
        .detach(|| {
            pathwave::Scene::load_with(&path, 256, 256, &options).map(|s| (s, file_cameras(&path)))
        })
        .map_err(|e| load_error(&file, e))?;
    Ok(Scene {
        inner,
        file,
        cameras,
        load_seconds: t.elapsed().as_secs_f64(),
    })
}

/// The camera `value` names: a `Camera`, or an index or name among the file's cameras.
pub fn pick_camera(cameras: &[Camera], value: &Bound<'_, PyAny>) -> PyResult<Camera> {
    if let Ok(c) = value.extract::<Camera>() {
        return Ok(c);
    }
    let names = || {
        let n: Vec<String> = cameras.iter().filter_map(|c| c.name.clone()).collect();
        if n.is_empty() {
            "the file has none".to_string()
        } else {
            format!("the file has {}", n.join(", "))
        }
    };
    if let Ok(i) = value.extract::<i64>() {
        let n = cameras.len() as i64;
        let k = if i < 0 { i + n } else { i };
        return match usize::try_from(k).ok().and_then(|k| cameras.get(k)) {
            Some(c) => Ok(c.clone()),
            None => Err(bad_arg("camera", format!("no camera {i}: {}", names()))),
        };
    }
    if let Ok(name) = value.extract::<String>() {
        return match cameras.iter().find(|c| c.name.as_deref() == Some(&name)) {
            Some(c) => Ok(c.clone()),
            None => Err(bad_arg(
                "camera",
                format!("no camera named '{name}': {}", names()),
            )),
        };
    }
    Err(bad_arg(
        "camera",
        "give a pathwave.Camera, or the index or name of one of the scene's cameras",
    ))
}

#[pymethods]
impl Scene {
    /// The camera renders start from. Set it to a `Camera`, or to an index or a name of
    /// `cameras`.
    #[getter]
    fn get_camera(&self) -> Camera {
        let name = self
            .cameras
            .iter()
            .find(|c| {
                c.inner.position == self.inner.camera.position
                    && c.inner.forward == self.inner.camera.forward
            })
            .and_then(|c| c.name.clone());
        Camera {
            inner: self.inner.camera,
            name,
        }
    }

    #[setter]
    fn set_camera(&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let c = pick_camera(&self.cameras, value)?;
        let (width, height) = (self.inner.camera.width, self.inner.camera.height);
        self.inner.camera = pathwave::scene::Camera {
            width,
            height,
            ..c.inner
        };
        // A camera of one's own is not framed again for each render's aspect ratio.
        self.inner.framed = None;
        Ok(())
    }

    /// The file's perspective cameras, the one the file renders from first.
    #[getter]
    fn cameras(&self) -> Vec<Camera> {
        self.cameras.clone()
    }

    /// The scene's name (the file's stem).
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The glTF file, as given to `load`.
    #[getter]
    fn file(&self) -> &str {
        &self.file
    }

    /// Triangles in the scene.
    #[getter]
    fn triangles(&self) -> usize {
        self.inner.triangle_count()
    }

    /// The scene's bounding box: ((min x, y, z), (max x, y, z)).
    #[getter]
    fn bounds(&self) -> ((f32, f32, f32), (f32, f32, f32)) {
        let b = self.inner.bounds();
        ((b.min.x, b.min.y, b.min.z), (b.max.x, b.max.y, b.max.z))
    }

    /// What the loader warned of (unsupported features, skipped elements), one line each.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.inner.warnings.iter().map(|w| w.to_string()).collect()
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}, {} triangles, {} file cameras)",
            self.file,
            self.inner.triangle_count(),
            self.cameras.len()
        )
    }
}
