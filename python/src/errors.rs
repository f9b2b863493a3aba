//! pathwave's errors as Python exceptions: `SceneError` for a scene that cannot be loaded,
//! `DeviceError` for Vulkan, `ValueError` for bad arguments and settings, `OSError` for files.

use pyo3::exceptions::{PyException, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(
    pathwave,
    SceneError,
    PyException,
    "A scene that cannot be loaded: `file` is the glTF file, `element` the part of it at fault \
     (\"node 3\", \"mesh 0 primitive 1\"; None where the whole file is), `why` what is wrong."
);
pyo3::create_exception!(
    pathwave,
    DeviceError,
    PyException,
    "The Vulkan device: none there, a missing feature, a failed call, a shader that does not \
     compile, or a device that stopped answering (the renderer then refuses further renders)."
);

/// A `SceneError` for `file` with the loader's message, its `element` split off where the
/// message starts with one ("node 3: ...").
pub fn scene_error(file: &str, why: &str) -> PyErr {
    let element = why.split_once(": ").map(|(head, _)| head).filter(|h| {
        h.split_whitespace()
            .any(|w| w.chars().all(|c| c.is_ascii_digit()))
    });
    let err = SceneError::new_err(format!("{file}: {why}"));
    Python::attach(|py| {
        let value = err.value(py);
        let _ = value.setattr("file", file);
        let _ = value.setattr("element", element);
        let _ = value.setattr("why", why);
    });
    err
}

/// The Python exception of a library error outside loading a scene.
pub fn to_py(e: pathwave::Error) -> PyErr {
    use pathwave::Error as E;
    match &e {
        E::Settings(m) => PyValueError::new_err(m.clone()),
        E::Io { .. } | E::Write { .. } => PyOSError::new_err(e.to_string()),
        E::Image { .. } => PyValueError::new_err(e.to_string()),
        E::Gltf { path, message } => scene_error(&path.display().to_string(), message),
        E::Vulkan(_) | E::DeviceFault(_) | E::Shader { .. } => DeviceError::new_err(e.to_string()),
        E::Strict(_) => PyRuntimeError::new_err(e.to_string()),
    }
}

/// `to_py` for the errors of loading `file`: every one is a `SceneError`.
pub fn load_error(file: &str, e: pathwave::Error) -> PyErr {
    use pathwave::Error as E;
    match e {
        E::Gltf { message, .. } => scene_error(file, &message),
        E::Io { cause, .. } => scene_error(file, &format!("cannot read the file: {cause}")),
        E::Image { path, message } => scene_error(file, &format!("{}: {message}", path.display())),
        other => to_py(other),
    }
}

/// A `ValueError` that names the argument at fault.
pub fn bad_arg(name: &str, why: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(format!("{name}: {why}"))
}
