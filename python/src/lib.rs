//! `pathwave._pathwave`: the Python bindings of pathwave (PyO3). The package `pathwave` (the
//! Python files beside this crate) re-exports what this module defines and adds the pure-Python
//! parts (`pathwave.render`, `pathwave.testing`).

mod camera;
mod compare;
mod errors;
mod image;
mod renderer;
mod scene;
mod settings;

use pyo3::prelude::*;

/// Renders glTF 2.0 scenes by path tracing, light tracing and bdpt on the CPU or Vulkan.
#[pymodule]
fn _pathwave(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SceneError", py.get_type::<errors::SceneError>())?;
    m.add("DeviceError", py.get_type::<errors::DeviceError>())?;
    m.add_class::<camera::Camera>()?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<renderer::Renderer>()?;
    m.add_class::<image::Image>()?;
    m.add_class::<compare::Report>()?;
    m.add_function(wrap_pyfunction!(scene::load, m)?)?;
    m.add_function(wrap_pyfunction!(image::read, m)?)?;
    m.add_function(wrap_pyfunction!(image::merge, m)?)?;
    m.add_function(wrap_pyfunction!(compare::compare, m)?)?;
    m.add_function(wrap_pyfunction!(compare::write_heatmap, m)?)?;
    m.add_function(wrap_pyfunction!(compare::save_array, m)?)?;
    m.add_function(wrap_pyfunction!(renderer::devices, m)?)?;
    Ok(())
}
