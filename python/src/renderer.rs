//! `pathwave.Renderer`: one scene on one backend, rendered as often as asked. It keeps the
//! device, the compiled kernels and the uploaded scene between renders; the GIL is released
//! while it renders, and a lock makes renders from several Python threads take turns.

use crate::camera::Camera;
use crate::errors::{bad_arg, to_py};
use crate::image::{Image, Made};
use crate::scene::Scene;
use crate::settings::{self, Lights, Numbers};
use pathwave::api::{Ending, Steps};
use pathwave::scene::{Bounds, EnvironmentMap};
use pathwave::{Backend, Render, RenderSettings};
use pyo3::exceptions::PyRuntimeWarning;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

/// The library's renderer and what the bindings remember of its scene.
pub struct Held {
    pub renderer: pathwave::Renderer,
    /// The scene's file, its name and its own cameras (`camera=` by index or name).
    pub scene_file: String,
    pub file_cameras: Vec<Camera>,
    /// The scene's camera as loaded (or set on the `Scene`), and the bounds it frames where
    /// the file has none (it is framed again for each render's aspect ratio).
    pub camera: pathwave::scene::Camera,
    pub framed: Option<Bounds>,
    /// The scene's own lights, and those of the last render.
    own_lights: pathwave::scene::Emitters,
    own_warnings: Vec<pathwave::Warning>,
    lights: Lights,
    pub load_seconds: f64,
    /// Scene fingerprints (`Scene::fingerprint`, slow on big textures) by camera and lights,
    /// made when a part is first saved.
    pub fingerprints: Vec<(String, String)>,
}

/// `Held` behind the renderer's lock.
pub struct Locked(pub Held);

// SAFETY: the library's renderer holds Vulkan handles and pointers into mapped device memory
// (host memory of this process, usable from any thread); Vulkan asks only that one thread at a
// time use them, which the `Mutex` around `Locked` ensures. Nothing in it is tied to a thread.
unsafe impl Send for Locked {}

/// A renderer just opened, on its way from the thread that opened it without the GIL.
struct Opened(pathwave::Renderer);

// SAFETY: as for `Locked`: the renderer is moved, never shared, between threads.
unsafe impl Send for Opened {}

/// A render's turn on the renderer: waited for without the GIL (the render that has it takes
/// the GIL between its steps), so the lock it then takes is free.
pub struct Turn<'a> {
    owner: &'a Renderer,
    guard: Option<MutexGuard<'a, Locked>>,
}

impl std::ops::Deref for Turn<'_> {
    type Target = Locked;
    fn deref(&self) -> &Locked {
        self.guard.as_ref().expect("held until dropped")
    }
}

impl std::ops::DerefMut for Turn<'_> {
    fn deref_mut(&mut self) -> &mut Locked {
        self.guard.as_mut().expect("held until dropped")
    }
}

impl Drop for Turn<'_> {
    fn drop(&mut self) {
        self.guard = None;
        *self.owner.busy.lock().unwrap_or_else(|p| p.into_inner()) = false;
        self.owner.free.notify_one();
    }
}

/// Renders one scene on one backend, as often as asked.
///
/// `Renderer(scene, backend="auto", device=None)`: `backend` is "auto" (Vulkan where there is a
/// device, else the CPU with a warning), "cpu" or "vulkan"; `device` picks a Vulkan device by
/// index or name substring (`pathwave.devices()`). The renderer keeps the device, the compiled
/// kernels and the uploaded scene between renders: a second render with the same integrator,
/// size, depth and AOVs compiles and uploads nothing, from any camera and seed.
#[pyclass(module = "pathwave", frozen)]
pub struct Renderer {
    held: Mutex<Locked>,
    /// Whether a `Turn` is out, and its end signalled.
    busy: Mutex<bool>,
    free: std::sync::Condvar,
    backend: &'static str,
    device_name: Option<String>,
    fallback: Option<String>,
    /// `Renderer.camera` (None: the scene's).
    camera: Mutex<Option<Camera>>,
    /// The scene's file cameras (`Held::file_cameras` too).
    file_cameras: Vec<Camera>,
}

fn parse_backend(name: &str) -> PyResult<Backend> {
    match name {
        "auto" => Ok(Backend::Auto),
        "cpu" => Ok(Backend::Cpu),
        "vulkan" => Ok(Backend::Vulkan),
        _ => Err(bad_arg(
            "backend",
            format!("unknown backend '{name}' (auto, cpu or vulkan)"),
        )),
    }
}

impl Renderer {
    /// The renderer's turn, waited for without the GIL.
    fn lock<'a>(&'a self, py: Python<'_>) -> Turn<'a> {
        py.detach(|| {
            let mut busy = self.busy.lock().unwrap_or_else(|p| p.into_inner());
            while *busy {
                busy = self.free.wait(busy).unwrap_or_else(|p| p.into_inner());
            }
            *busy = true;
        });
        Turn {
            owner: self,
            guard: Some(self.held.lock().unwrap_or_else(|p| p.into_inner())),
        }
    }

    /// The camera of a render: `camera=`, else `Renderer.camera`, else the scene's (framed
    /// for the image's aspect ratio where the file has none).
    fn camera_for(
        &self,
        held: &Held,
        camera: Option<&Bound<'_, PyAny>>,
        s: &RenderSettings,
    ) -> PyResult<pathwave::scene::Camera> {
        let chosen = match camera {
            Some(c) => Some(pick(held, c)?),
            None => self
                .camera
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .clone(),
        };
        Ok(match (chosen, held.framed) {
            (Some(c), _) => c.inner,
            (None, Some(bounds)) => pathwave::scene::Camera::framing(bounds, s.width, s.height),
            (None, None) => held.camera,
        })
    }
}

/// `camera=` as a Camera, or an index or name among the scene's file cameras.
fn pick(held: &Held, value: &Bound<'_, PyAny>) -> PyResult<Camera> {
    crate::scene::pick_camera(&held.file_cameras, value)
}

/// Sets the lights of the next render where they differ from the last one's.
fn apply_lights(held: &mut Held, lights: &Lights) -> pathwave::Result<()> {
    if &held.lights == lights {
        return Ok(());
    }
    let (own, warnings) = (held.own_lights.clone(), held.own_warnings.clone());
    let map = match lights {
        Lights::Map(path, scale, rotation) => Some(EnvironmentMap::load(path, *scale, *rotation)?),
        _ => None,
    };
    held.renderer.edit_scene(|scene| {
        scene.emitters = own;
        scene.warnings = warnings;
        match (lights, map) {
            (Lights::Radiance(rgb), _) => scene.set_environment_radiance(glam::Vec3::from(*rgb)),
            (Lights::Map(..), Some((map, warning))) => {
                scene.warnings.extend(warning);
                scene.set_environment_map(map)
            }
            _ => Ok(()),
        }
    })?;
    held.lights = lights.clone();
    Ok(())
}

/// What a render in steps reports back to Python between its steps.
struct Watch<'a> {
    done: AtomicU64,
    total: u64,
    on_progress: Option<&'a Py<PyAny>>,
    /// The exception that stopped the render (KeyboardInterrupt, or the callback's).
    error: Mutex<Option<PyErr>>,
    /// The callback returned True.
    stopped: std::sync::atomic::AtomicBool,
}

impl Watch<'_> {
    /// Asked between steps, with the GIL taken for the moment: Ctrl-C, then the callback.
    fn cancel(&self) -> bool {
        Python::attach(|py| {
            let outcome = py.check_signals().and_then(|()| match self.on_progress {
                Some(cb) => {
                    let done = self.done.load(Ordering::Relaxed);
                    cb.call1(py, (done, self.total))?.bind(py).is_truthy()
                }
                None => Ok(false),
            });
            match outcome {
                Ok(stop) => {
                    self.stopped.fetch_or(stop, Ordering::Relaxed);
                    stop
                }
                Err(e) => {
                    *self.error.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                    true
                }
            }
        })
    }
}

type Rendered = (Render, Option<pathwave::film::stats::Variance>);

impl Locked {
    /// One render (or batches, with `variance`), in steps that `watch` may stop.
    fn render(
        &mut self,
        s: &RenderSettings,
        batches: Option<u32>,
        watch: &Watch,
    ) -> pathwave::Result<Rendered> {
        let r = &mut self.0.renderer;
        let progress = |n: u64| {
            watch.done.fetch_add(n, Ordering::Relaxed);
        };
        match batches {
            Some(b) => r.render_batches(s, b, &progress).map(|(r, v)| (r, Some(v))),
            None => {
                let cancel = || watch.cancel();
                let steps = Steps {
                    cancel: Some(&cancel),
                    ..Default::default()
                };
                r.render_steps(s, steps, &progress, &mut |_| Ok(()))
                    .map(|r| (r, None))
            }
        }
    }

    fn apply_lights(&mut self, lights: &Lights) -> pathwave::Result<()> {
        apply_lights(&mut self.0, lights)
    }

    fn fingerprint(
        &mut self,
        camera: &pathwave::scene::Camera,
        lights: &Lights,
    ) -> pathwave::Result<String> {
        self.apply_lights(lights)?;
        // Every render sets its own camera, so this one need not be put back.
        self.0.renderer.set_camera(*camera);
        Ok(self.0.renderer.scene().fingerprint())
    }
}

/// `Locked::render` with the GIL released; the exception that stopped it, if one did.
fn run(
    py: Python<'_>,
    locked: &mut Locked,
    s: &RenderSettings,
    batches: Option<u32>,
    watch: &Watch,
) -> PyResult<Rendered> {
    let outcome = py.detach(|| locked.render(s, batches, watch));
    if let Some(e) = watch.error.lock().unwrap_or_else(|p| p.into_inner()).take() {
        return Err(e);
    }
    outcome.map_err(to_py)
}

#[pymethods]
impl Renderer {
    #[new]
    #[pyo3(signature = (scene, backend = "auto", device = None))]
    fn new(
        py: Python<'_>,
        scene: PyRef<'_, Scene>,
        backend: &str,
        device: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Renderer> {
        let backend = parse_backend(backend)?;
        let selector = match device {
            None => None,
            Some(d) => Some(d.str()?.to_string()),
        };
        let copy = scene.inner.clone();
        let Opened(renderer) = py
            .detach(|| {
                pathwave::Renderer::with_scene(copy, backend, selector.as_deref()).map(Opened)
            })
            .map_err(to_py)?;
        let fallback = renderer.fallback().map(|e| e.to_string());
        if let Some(why) = &fallback {
            let category = py.get_type::<PyRuntimeWarning>();
            PyErr::warn(
                py,
                &category,
                &std::ffi::CString::new(format!("{why}; rendering on the CPU (for Vulkan on the CPU: apt-get install mesa-vulkan-drivers)")).unwrap_or_default(),
                1,
            )?;
        }
        Ok(Renderer {
            backend: match renderer.backend() {
                Backend::Cpu => "cpu",
                _ => "vulkan",
            },
            device_name: renderer.device_name().map(str::to_string),
            fallback,
            camera: Mutex::new(None),
            file_cameras: scene.cameras.clone(),
            busy: Mutex::new(false),
            free: std::sync::Condvar::new(),
            held: Mutex::new(Locked(Held::new(renderer, &scene))),
        })
    }

    /// The backend it renders on: "cpu" or "vulkan".
    #[getter]
    fn backend(&self) -> &'static str {
        self.backend
    }

    /// The Vulkan device's name (None on the CPU).
    #[getter]
    fn device(&self) -> Option<String> {
        self.device_name.clone()
    }

    /// Why backend="auto" took the CPU (None where it did not).
    #[getter]
    fn fallback(&self) -> Option<String> {
        self.fallback.clone()
    }

    /// The camera of renders that give none (None: the scene's). Set it to a `Camera`, an
    /// index or name of the scene's file cameras, or None.
    #[getter]
    fn get_camera(&self) -> Option<Camera> {
        self.camera
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clone()
    }

    #[setter]
    fn set_camera(&self, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let picked = match value {
            None => None,
            // The file's cameras, copied outside the lock: a setter never waits for a render.
            Some(v) => Some(crate::scene::pick_camera(&self.file_cameras, v)?),
        };
        *self.camera.lock().unwrap_or_else(|p| p.into_inner()) = picked;
        Ok(())
    }

    /// Renders the scene and returns the `Image`.
    ///
    /// - `integrator`: "path", "light", "bdpt", "vcm", "bpm" or "ppm" (vertex merging, with
    ///   `merge_radius`: r_1 in scene units, None for the default; `merge_alpha`: how fast the
    ///   radius shrinks; `light_paths`: per iteration, None for one per pixel); `spp`: samples per pixel (light tracing: light
    ///   paths per pixel); `samples`: `range(START, END)` of them instead of 0..spp (a part that
    ///   `pathwave.merge` joins with the rest).
    /// - `width`, `height`: the image; `max_depth`: path segments from the camera (1: emitters
    ///   seen directly; -1: unbounded); `seed`; `sampler`: "sobol", "zsobol" or "independent"
    ///   (`sampler_budget`: zsobol's budget).
    /// - `aovs`: of "albedo", "normal", "depth" (None: all three; none with `variance`).
    /// - `environment`: a radiance or an .exr/.hdr image around the scene
    ///   (`environment_scale`, `environment_rotation` in degrees about +Y); `background`: a
    ///   constant (R, G, B) radiance. Both for this render only.
    /// - `camera`: a `Camera`, or an index or name of the scene's file cameras.
    /// - `variance=True`: `batches` independent batches; the image is their mean, and
    ///   `Image.variance` the per-pixel variance of that mean.
    /// - `on_progress(done, total)`: called between steps (about a second apart) with the
    ///   samples done; returning True stops the render early (the image holds the samples done),
    ///   raising stops it with that exception. Ctrl-C raises KeyboardInterrupt within a step.
    ///   The renderer stays usable either way.
    #[pyo3(signature = (*, integrator = "path", spp = 64, width = 256, height = 256,
        max_depth = 8, seed = 0, samples = None, aovs = None, environment = None,
        background = None, environment_scale = 1.0, environment_rotation = 0.0, camera = None,
        sampler = "sobol", sampler_budget = None, merge_radius = None, merge_alpha = 0.75,
        light_paths = None, variance = false, batches = 16, on_progress = None))]
    // Python's keyword arguments, one each.
    #[allow(clippy::too_many_arguments)]
    fn render(
        slf: &Bound<'_, Self>,
        py: Python<'_>,
        integrator: &str,
        spp: i64,
        width: i64,
        height: i64,
        max_depth: i64,
        seed: i64,
        samples: Option<&Bound<'_, PyAny>>,
        aovs: Option<Vec<String>>,
        environment: Option<&Bound<'_, PyAny>>,
        background: Option<&Bound<'_, PyAny>>,
        environment_scale: f64,
        environment_rotation: f64,
        camera: Option<&Bound<'_, PyAny>>,
        sampler: &str,
        sampler_budget: Option<i64>,
        merge_radius: Option<f64>,
        merge_alpha: f64,
        light_paths: Option<i64>,
        variance: bool,
        batches: i64,
        on_progress: Option<Py<PyAny>>,
    ) -> PyResult<Image> {
        let names = match aovs {
            Some(list) => list,
            None if variance => Vec::new(),
            None => vec!["albedo".into(), "normal".into(), "depth".into()],
        };
        let mut aov_list = names
            .iter()
            .map(|n| settings::aov(n))
            .collect::<PyResult<Vec<_>>>()?;
        aov_list.sort();
        aov_list.dedup();
        let numbers = Numbers {
            spp,
            width,
            height,
            max_depth,
            seed,
            sampler_budget,
            merging: (merge_radius, merge_alpha, light_paths),
        };
        let s = settings::settings(integrator, sampler, &numbers, samples, !aov_list.is_empty())?;
        if variance && !aov_list.is_empty() {
            return Err(bad_arg(
                "aovs",
                "a render with variance keeps no AOVs: give aovs=()",
            ));
        }
        let batches = match variance {
            false => None,
            true => Some(
                u32::try_from(batches)
                    .ok()
                    .filter(|b| *b >= 2)
                    .ok_or_else(|| {
                        bad_arg("batches", format!("must be at least 2 (got {batches})"))
                    })?,
            ),
        };
        let lights = settings::lights(
            environment,
            background,
            environment_scale,
            environment_rotation,
        )?;
        let this = slf.get();
        let mut guard = this.lock(py);
        let locked: &mut Locked = &mut guard;
        let cam = this.camera_for(&locked.0, camera, &s)?;
        py.detach(|| locked.apply_lights(&lights)).map_err(to_py)?;
        locked.0.renderer.set_camera(cam);
        this.warn_depth(py, &s)?;
        let total = s.sample_count() as u64 * s.width as u64 * s.height as u64;
        let watch = Watch {
            done: AtomicU64::new(0),
            total,
            on_progress: on_progress.as_ref(),
            error: Mutex::new(None),
            stopped: Default::default(),
        };
        let (render, var) = run(py, locked, &s, batches, &watch)?;
        if let (Some(cb), Ending::Finished) = (&on_progress, render.ending) {
            cb.call1(py, PyTuple::new(py, [total, total])?)?;
        }
        let made = Made {
            settings: s,
            aovs: aov_list,
            // At the render's size, as the part's fingerprint hashes it.
            camera: locked.0.renderer.scene().camera,
            lights,
            batches,
            renderer: slf.clone().unbind(),
        };
        Image::from_render(py, &locked.0, render, var, made)
    }

    fn __repr__(&self) -> String {
        format!(
            "Renderer(backend={:?}, device={})",
            self.backend,
            crate::camera::py_repr(self.device_name.as_deref())
        )
    }
}

impl Renderer {
    /// The scene's fingerprint (`Scene::fingerprint`) under `camera` and `lights`, as a part
    /// records it: made once for each, the first time a part of theirs is saved.
    pub fn fingerprint(
        &self,
        py: Python<'_>,
        camera: &pathwave::scene::Camera,
        lights: &Lights,
    ) -> PyResult<String> {
        let key = format!("{camera:?} {lights:?}");
        let mut guard = self.lock(py);
        let locked: &mut Locked = &mut guard;
        if let Some((_, f)) = locked.0.fingerprints.iter().find(|(k, _)| *k == key) {
            return Ok(f.clone());
        }
        let f = py
            .detach(|| locked.fingerprint(camera, lights))
            .map_err(to_py)?;
        locked.0.fingerprints.push((key, f.clone()));
        Ok(f)
    }

    /// The CLI's warning where the wavefront cuts the depth.
    fn warn_depth(&self, py: Python<'_>, s: &RenderSettings) -> PyResult<()> {
        let max = pathwave::wavefront::MAX_BOUNCES;
        if self.backend == "vulkan" && s.max_depth.segments() > max {
            let category = py.get_type::<PyRuntimeWarning>();
            let text = format!(
                "the Vulkan backend traces at most {max} segments; max_depth is cut to that"
            );
            PyErr::warn(
                py,
                &category,
                &std::ffi::CString::new(text).unwrap_or_default(),
                1,
            )?;
        }
        Ok(())
    }
}

impl Held {
    fn new(mut renderer: pathwave::Renderer, scene: &Scene) -> Held {
        renderer.keep_wavefront(true);
        let s = renderer.scene();
        Held {
            scene_file: scene.file.clone(),
            file_cameras: scene.cameras.clone(),
            camera: s.camera,
            framed: s.framed,
            own_lights: s.emitters.clone(),
            own_warnings: s.warnings.clone(),
            lights: Lights::Scene,
            load_seconds: scene.load_seconds,
            fingerprints: Vec::new(),
            renderer,
        }
    }
}

/// The Vulkan devices there are, each a dict of the limits that matter to pathwave (empty
/// without a Vulkan loader).
#[pyfunction]
pub fn devices(py: Python<'_>) -> PyResult<Vec<Py<PyAny>>> {
    let list = py.detach(pathwave::api::devices).unwrap_or_default();
    let json = py.import("json")?;
    list.iter()
        .map(|d| {
            let text = serde_json::to_string(d).map_err(|e| bad_arg("devices", e))?;
            Ok(json.call_method1("loads", (text,))?.unbind())
        })
        .collect()
}
