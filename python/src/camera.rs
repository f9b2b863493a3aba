//! `pathwave.Camera`: a pinhole, made by `look_at` or read from a glTF file's camera nodes.

use crate::errors::bad_arg;
use glam::{Mat4, Vec3};
use pyo3::prelude::*;
use std::path::Path;

/// A pinhole camera: where it is, where it looks, which way is up, and its vertical field of
/// view. The image size is the render's (`Renderer.render(width=, height=)`).
///
/// Make one with `Camera.look_at(origin, target, up, fov_y_degrees)`, or take one of a
/// scene's file cameras (`Scene.cameras`).
#[pyclass(module = "pathwave", frozen, from_py_object)]
#[derive(Clone)]
pub struct Camera {
    pub inner: pathwave::scene::Camera,
    /// The file's name for it (the camera's, else its node's), or None.
    #[pyo3(get)]
    pub name: Option<String>,
}

/// A point or direction given as any sequence of three numbers.
fn vec3(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Vec3> {
    let xs: Vec<f64> = v
        .extract()
        .map_err(|_| bad_arg(name, "give three numbers (x, y, z)"))?;
    let [x, y, z] = xs[..] else {
        return Err(bad_arg(
            name,
            format!("give three numbers (x, y, z), not {}", xs.len()),
        ));
    };
    let v = Vec3::new(x as f32, y as f32, z as f32);
    if !v.is_finite() {
        return Err(bad_arg(name, format!("{v} is not a finite point")));
    }
    Ok(v)
}

/// `value` as Python writes it: a quoted string or None.
pub fn py_repr(value: Option<&str>) -> String {
    value.map_or("None".to_string(), |v| format!("'{v}'"))
}

fn tuple(v: Vec3) -> (f32, f32, f32) {
    (v.x, v.y, v.z)
}

#[pymethods]
impl Camera {
    /// A camera at `origin` looking at `target`, with `up` giving the vertical (default +Y; it
    /// need not be orthogonal to the view) and a vertical field of view of `fov_y_degrees`.
    /// Points are any three numbers: tuples, lists, numpy arrays.
    #[staticmethod]
    #[pyo3(signature = (origin, target, up = None, fov_y_degrees = 45.0))]
    fn look_at(
        origin: &Bound<'_, PyAny>,
        target: &Bound<'_, PyAny>,
        up: Option<&Bound<'_, PyAny>>,
        fov_y_degrees: f64,
    ) -> PyResult<Camera> {
        let (o, t) = (vec3("origin", origin)?, vec3("target", target)?);
        let u = match up {
            Some(u) => vec3("up", u)?,
            None => Vec3::Y,
        };
        if (t - o).length() < 1e-12 {
            return Err(bad_arg("target", "is the origin: the camera looks nowhere"));
        }
        if (t - o).normalize().cross(u).length() < 1e-6 {
            return Err(bad_arg("up", "is parallel to the view direction (or zero)"));
        }
        if !(fov_y_degrees > 0.0 && fov_y_degrees < 180.0) {
            return Err(bad_arg(
                "fov_y_degrees",
                format!("{fov_y_degrees} is not between 0 and 180"),
            ));
        }
        let yfov = (fov_y_degrees as f32).to_radians();
        Ok(Camera {
            inner: pathwave::scene::Camera::look_at(o, t, u, yfov, 1, 1),
            name: None,
        })
    }

    /// The pinhole's position (x, y, z).
    #[getter]
    fn position(&self) -> (f32, f32, f32) {
        tuple(self.inner.position)
    }

    /// The unit direction the camera looks along.
    #[getter]
    fn forward(&self) -> (f32, f32, f32) {
        tuple(self.inner.forward)
    }

    /// The unit vertical of the image (orthogonal to `forward`).
    #[getter]
    fn up(&self) -> (f32, f32, f32) {
        tuple(self.inner.up)
    }

    /// The unit horizontal of the image, to the right.
    #[getter]
    fn right(&self) -> (f32, f32, f32) {
        tuple(self.inner.right)
    }

    /// The vertical field of view in degrees.
    #[getter]
    fn fov_y_degrees(&self) -> f32 {
        (2.0 * self.inner.tan_half_fov_y.atan()).to_degrees()
    }

    fn __repr__(&self) -> String {
        let p = self.inner.position;
        let f = self.inner.forward;
        format!(
            "Camera(name={}, position=({:.4}, {:.4}, {:.4}), forward=({:.4}, {:.4}, {:.4}), fov_y_degrees={:.3})",
            py_repr(self.name.as_deref()),
            p.x,
            p.y,
            p.z,
            f.x,
            f.y,
            f.z,
            self.fov_y_degrees()
        )
    }
}

/// The perspective cameras of a glTF file's scene, in the order the loader meets them (so the
/// first is the one it renders from), each named by its camera or its node. Cameras the loader
/// skips (degenerate, orthographic) are left out.
pub fn file_cameras(path: &Path) -> Vec<Camera> {
    let Ok(doc) = gltf::Gltf::open(path) else {
        return Vec::new();
    };
    let Some(scene) = doc.default_scene().or_else(|| doc.scenes().next()) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for node in scene.nodes() {
        visit(&node, Mat4::IDENTITY, 0, &mut out);
    }
    out
}

fn visit(node: &gltf::Node, parent: Mat4, depth: usize, out: &mut Vec<Camera>) {
    // The loader refuses deeper nesting (a cycle); so do we, silently.
    if depth > 256 {
        return;
    }
    let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
    if let Some(cam) = node.camera() {
        if let gltf::camera::Projection::Perspective(p) = cam.projection() {
            let c = pathwave::scene::Camera::from_node_matrix(world, p.yfov(), 1, 1);
            let finite = [c.position, c.right, c.up, c.forward]
                .iter()
                .all(|v| v.is_finite());
            if finite && p.yfov() > 0.0 && p.yfov() < std::f32::consts::PI {
                let name = cam
                    .name()
                    .or(node.name())
                    .map(str::to_string)
                    .unwrap_or_else(|| format!("camera {}", cam.index()));
                out.push(Camera {
                    inner: c,
                    name: Some(name),
                });
            }
        }
    }
    for child in node.children() {
        visit(&child, world, depth + 1, out);
    }
}
