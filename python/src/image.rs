//! `pathwave.Image`: a render's image as numpy arrays (linear RGB, row 0 at the top), its AOVs,
//! variance and figures, saved as the CLI saves them; `pathwave.read` and `pathwave.merge`.

use crate::errors::{bad_arg, to_py};
use crate::renderer::{Held, Renderer};
use crate::settings::Lights;
use numpy::{PyArray1, PyArray3, PyArrayMethods, PyUntypedArrayMethods};
use pathwave::api::Compile;
use pathwave::film::part::{self, Aov, AovSums, Part, PartInfo, PartSettings};
use pathwave::film::stats::Variance;
use pathwave::film::sums::FilmSums;
use pathwave::film::{Film, Tonemap};
use pathwave::{Backend, Render, RenderSettings, SamplerKind};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// What a render was made with, besides its settings' numbers.
pub struct Made {
    pub settings: RenderSettings,
    pub aovs: Vec<Aov>,
    pub camera: pathwave::scene::Camera,
    pub lights: Lights,
    pub batches: Option<u32>,
    pub renderer: Py<Renderer>,
}

/// Where an image's part description gets its scene fingerprint, made only when it is saved.
struct Source {
    renderer: Py<Renderer>,
    camera: pathwave::scene::Camera,
    lights: Lights,
}

/// A rendered (or read) image. `rgb` is a read-only float32 numpy array of shape
/// (height, width, 3), linear radiance, row 0 at the top; `np.asarray(image)` gives it too.
/// A render also has its exact sums (`sums`), AOVs (`aov(name)`), figures (`stats`) and, with
/// `variance=True`, the per-pixel variance of its mean (`variance`).
#[pyclass(module = "pathwave", frozen)]
pub struct Image {
    rgb: Py<PyArray3<f32>>,
    width: u32,
    height: u32,
    sums: Option<FilmSums>,
    aovs: Option<AovSums>,
    variance: Option<Py<PyArray3<f32>>>,
    batches: Option<u32>,
    stats: Option<String>,
    /// The part's description (its fingerprint filled in at the first save), where the image
    /// holds sums.
    info: Mutex<Option<PartInfo>>,
    source: Option<Source>,
}

/// The pixels as a numpy array of shape (height, width, 3), without a copy: the film's
/// vector of `Vec3` becomes one of f32.
pub fn film_array<'py>(py: Python<'py>, film: Film) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let (w, h) = (film.width as usize, film.height as usize);
    let mut pixels = std::mem::ManuallyDrop::new(film.pixels);
    let (ptr, len, cap) = (pixels.as_mut_ptr(), pixels.len(), pixels.capacity());
    // SAFETY: glam's Vec3 is #[repr(C)] { x, y, z: f32 } (12 bytes, align 4, asserted), so
    // `len` of them are 3 × `len` f32 in the same allocation, whose layout (align 4, 12 × cap
    // bytes) is that of a Vec<f32> of capacity 3 × cap; the original vector is not dropped.
    let floats = unsafe {
        const _: () = assert!(std::mem::size_of::<glam::Vec3>() == 12);
        const _: () = assert!(std::mem::align_of::<glam::Vec3>() == 4);
        Vec::from_raw_parts(ptr.cast::<f32>(), len * 3, cap * 3)
    };
    let flat = PyArray1::from_vec(py, floats);
    let array = flat.reshape([h, w, 3])?;
    array.call_method1("setflags", (false,))?;
    Ok(array)
}

/// The image in a numpy array (any float dtype, shape (H, W, 3)) as a film.
pub fn array_film(array: &Bound<'_, PyAny>, name: &str) -> PyResult<Film> {
    let np = array.py().import("numpy")?;
    let a = np.call_method1("ascontiguousarray", (array, "float32"))?;
    let a = a
        .cast_into::<PyArray3<f32>>()
        .map_err(|_| bad_arg(name, "must be an image of shape (height, width, 3)"))?;
    let shape = a.shape().to_vec();
    if shape[2] != 3 || shape[0] == 0 || shape[1] == 0 {
        return Err(bad_arg(
            name,
            format!("has shape {shape:?}; an image is (height, width, 3)"),
        ));
    }
    let ro = a.readonly();
    let data = ro.as_slice().map_err(|e| bad_arg(name, e))?;
    Ok(Film {
        width: shape[1] as u32,
        height: shape[0] as u32,
        pixels: data
            .chunks_exact(3)
            .map(|p| glam::Vec3::new(p[0], p[1], p[2]))
            .collect(),
    })
}

fn tonemap(name: &str) -> PyResult<Tonemap> {
    match name {
        "pbr-neutral" => Ok(Tonemap::PbrNeutral),
        "clamp" => Ok(Tonemap::Clamp),
        _ => Err(bad_arg(
            "tonemap",
            format!("unknown tone mapping '{name}' (pbr-neutral or clamp)"),
        )),
    }
}

impl Image {
    /// The image of `render` as `made` made it on `held`'s renderer.
    pub fn from_render(
        py: Python<'_>,
        held: &Held,
        render: Render,
        variance: Option<Variance>,
        made: Made,
    ) -> PyResult<Image> {
        let stats = stats_json(held, &made, &render)?;
        // A render in batches of their own seeds is no part of the seed's render: the CLI
        // writes it as a plain EXR, and so does `save`.
        let info = made
            .batches
            .is_none()
            .then(|| part_info(held, &made, &render));
        let (width, height) = (render.film.width, render.film.height);
        let var = match variance {
            Some(v) => Some(film_array(py, v.film)?.unbind()),
            None => None,
        };
        Ok(Image {
            rgb: film_array(py, render.film)?.unbind(),
            width,
            height,
            sums: info.as_ref().map(|_| render.sums),
            aovs: render.aovs,
            variance: var,
            batches: made.batches,
            stats: Some(stats),
            info: Mutex::new(info),
            source: Some(Source {
                renderer: made.renderer,
                camera: made.camera,
                lights: made.lights,
            }),
        })
    }

    /// An image read from a part (with its sums) or from a plain EXR.
    fn of_part(py: Python<'_>, p: Part) -> PyResult<Image> {
        let film = p.image();
        Ok(Image {
            width: film.width,
            height: film.height,
            rgb: film_array(py, film)?.unbind(),
            sums: Some(p.sums),
            aovs: p.aovs,
            variance: None,
            batches: None,
            stats: None,
            info: Mutex::new(Some(p.info)),
            source: None,
        })
    }

    /// The film the numpy array holds (a copy).
    pub fn film(&self, py: Python<'_>) -> PyResult<Film> {
        array_film(self.rgb.bind(py).as_any(), "image")
    }

    /// The part this image is (its description complete), where it holds sums.
    fn part(&self, py: Python<'_>) -> PyResult<Option<Part>> {
        let (Some(sums), Some(mut info)) =
            (&self.sums, self.info.lock().map_err(poisoned)?.clone())
        else {
            return Ok(None);
        };
        if info.scene_hash.is_empty() {
            if let Some(s) = &self.source {
                info.scene_hash = s.renderer.get().fingerprint(py, &s.camera, &s.lights)?;
                *self.info.lock().map_err(poisoned)? = Some(info.clone());
            }
        }
        // The Python API renders without adaptive sampling (`Render::adaptive` is None).
        Ok(Some(Part {
            info,
            sums: sums.clone(),
            aovs: self.aovs.clone(),
            adaptive: None,
        }))
    }

    /// The variance of the mean, with its batch count, where the render made one.
    pub fn variance_of(&self, py: Python<'_>) -> PyResult<Option<Variance>> {
        match &self.variance {
            None => Ok(None),
            Some(v) => Ok(Some(Variance {
                film: array_film(v.bind(py).as_any(), "variance")?,
                batches: self.batches,
            })),
        }
    }
}

fn poisoned<T>(_: T) -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err("an earlier call panicked holding the image")
}

/// A part's description of a render, as `pathwave render` writes it (the scene fingerprint
/// left empty until a save needs it).
fn part_info(held: &Held, made: &Made, r: &Render) -> PartInfo {
    let s = &made.settings;
    let vulkan = r.backend == Backend::Vulkan;
    PartInfo {
        format: part::FORMAT.into(),
        pathwave_version: env!("CARGO_PKG_VERSION").into(),
        build: part::BUILD_ID.into(),
        scene_file: held.scene_file.clone(),
        scene_hash: String::new(),
        settings: PartSettings {
            integrator: s.integrator,
            max_depth: s.max_depth.signed(),
            seed: s.seed,
            sampler: s.sampler,
            sampler_budget: match s.sampler {
                SamplerKind::ZSobol => s.resolved_sampler_budget().next_power_of_two(),
                _ => 0,
            },
            width: s.width,
            height: s.height,
            exact: !(vulkan && s.gpu.splat == pathwave::wavefront::Splat::Float),
            aovs: made.aovs.clone(),
            adaptive: s.resolved_adaptive(),
            merging: s.integrator.merges().then_some(s.merging),
        },
        samples: [r.sample_range.start, r.sample_range.end],
        requested: [s.samples.start, s.samples.end],
        backends: vec![match held.renderer.device_name() {
            Some(name) if vulkan => format!("vulkan: {name}"),
            _ => "cpu".to_string(),
        }],
        wall_seconds: r.seconds,
        invalid_samples: r.invalid_samples,
        saturated: r.saturated,
    }
}

/// The CLI's `--stats` JSON (src/cli/report.rs), field for field.
#[derive(serde::Serialize)]
struct RenderStats<'a> {
    scene: &'a str,
    scene_file: &'a str,
    integrator: pathwave::Integrator,
    backend: Backend,
    spp: u32,
    sample_range: [u32; 2],
    ending: pathwave::api::Ending,
    max_depth: i64,
    seed: u32,
    sampler: SamplerKind,
    resolution: [u32; 2],
    triangles: usize,
    bvh_nodes: usize,
    load_seconds: f64,
    bvh_seconds: f64,
    startup_seconds: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    compile: Option<Compile>,
    wall_seconds: f64,
    samples_per_second: f64,
    rays_traced: u64,
    rays_per_second: f64,
    invalid_samples: u64,
    saturated: u64,
    threads: usize,
    warnings: &'a [pathwave::Warning],
    #[serde(skip_serializing_if = "Option::is_none")]
    gpu: Option<&'a pathwave::wavefront::GpuStats>,
    #[serde(skip_serializing_if = "<[_]>::is_empty")]
    strategies: &'a [pathwave::render::StrategyCount],
}

fn stats_json(held: &Held, made: &Made, r: &Render) -> PyResult<String> {
    let scene = held.renderer.scene();
    let s = &made.settings;
    let setup = held.renderer.setup();
    let per_second = |n: u64| n as f64 / r.seconds.max(1e-9);
    // Without `Compile::apply` (the process's environment is the user's), the kernels are
    // optimised unless the user asked lavapipe otherwise.
    let quick = std::env::var("GALLIVM_PERF").is_ok_and(|v| v.contains("nopt"));
    let stats = RenderStats {
        scene: &scene.name,
        scene_file: &held.scene_file,
        integrator: s.integrator,
        backend: r.backend,
        spp: r.sample_range.end - r.sample_range.start,
        sample_range: [r.sample_range.start, r.sample_range.end],
        ending: r.ending,
        max_depth: s.max_depth.signed(),
        seed: s.seed,
        sampler: s.sampler,
        resolution: [s.width, s.height],
        triangles: scene.triangle_count(),
        bvh_nodes: held.renderer.bvh_nodes(),
        load_seconds: held.load_seconds,
        bvh_seconds: setup.bvh_seconds,
        startup_seconds: setup.startup_seconds,
        compile: (r.backend == Backend::Vulkan).then_some(if quick {
            Compile::Quick
        } else {
            Compile::Optimised
        }),
        wall_seconds: r.seconds,
        samples_per_second: per_second(r.samples),
        rays_traced: r.rays,
        rays_per_second: per_second(r.rays),
        invalid_samples: r.invalid_samples,
        saturated: r.saturated,
        threads: rayon::current_num_threads(),
        warnings: &r.warnings,
        gpu: r.gpu.as_ref(),
        strategies: &r.strategies,
    };
    serde_json::to_string_pretty(&stats).map_err(|e| bad_arg("stats", e))
}

/// `path` saved as `save` does, from the image's film (and part, for an EXR).
fn save_to(
    img: &Image,
    py: Python<'_>,
    path: &Path,
    tonemap: Tonemap,
    exposure: f32,
) -> PyResult<()> {
    let exr = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    match (exr, img.part(py)?) {
        (true, Some(p)) => py.detach(|| p.save(path)).map_err(to_py),
        _ => {
            let film = img.film(py)?;
            py.detach(|| film.save_with(path, exposure, tonemap))
                .map_err(to_py)
        }
    }
}

#[pymethods]
impl Image {
    /// Linear RGB, float32, shape (height, width, 3), row 0 at the top (read-only).
    #[getter]
    fn rgb(&self, py: Python<'_>) -> Py<PyArray3<f32>> {
        self.rgb.clone_ref(py)
    }

    #[getter]
    fn width(&self) -> u32 {
        self.width
    }

    #[getter]
    fn height(&self) -> u32 {
        self.height
    }

    /// The AOV `name` ("albedo", "normal": (H, W, 3); "depth": (H, W)), the mean over each
    /// pixel's camera samples. A `KeyError` where the render did not keep it.
    fn aov<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let want = crate::settings::aov(name)?;
        let (Some(sums), Some(info)) = (&self.aovs, self.info.lock().map_err(poisoned)?.clone())
        else {
            return Err(pyo3::exceptions::PyKeyError::new_err(format!(
                "{name}: the image has no AOVs"
            )));
        };
        if !info.settings.aovs.contains(&want) {
            return Err(pyo3::exceptions::PyKeyError::new_err(format!(
                "{name}: the render kept {:?}",
                info.settings.aovs
            )));
        }
        let means = sums.signed_means(info.sample_count());
        let (at, n) = match want {
            Aov::Albedo => (0, 3),
            Aov::Normal => (3, 3),
            Aov::Depth => (6, 1),
        };
        let flat: Vec<f32> = means.iter().flat_map(|m| m[at..at + n].to_vec()).collect();
        let (h, w) = (self.height as usize, self.width as usize);
        let a = PyArray1::from_vec(py, flat);
        let shaped = if n == 1 {
            a.reshape([h, w])?.into_any()
        } else {
            a.reshape([h, w, n])?.into_any()
        };
        Ok(shaped)
    }

    /// The AOVs the image holds.
    #[getter]
    fn aovs(&self) -> PyResult<Vec<String>> {
        let info = self.info.lock().map_err(poisoned)?;
        Ok(match (&self.aovs, info.as_ref()) {
            (Some(_), Some(i)) => i
                .settings
                .aovs
                .iter()
                .map(|a| format!("{a:?}").to_lowercase())
                .collect(),
            _ => Vec::new(),
        })
    }

    /// The per-pixel variance of the image's mean (float32, (H, W, 3)), from a render with
    /// `variance=True`; None otherwise.
    #[getter]
    fn variance(&self, py: Python<'_>) -> Option<Py<PyArray3<f32>>> {
        self.variance.as_ref().map(|v| v.clone_ref(py))
    }

    /// The batches the variance was estimated from (None without one).
    #[getter]
    fn batches(&self) -> Option<u32> {
        self.batches
    }

    /// The render's figures, as `pathwave render --stats` writes them (None for a read image).
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        match &self.stats {
            None => Ok(None),
            Some(s) => Ok(Some(py.import("json")?.call_method1("loads", (s,))?)),
        }
    }

    /// The part's description (how it was made: scene, settings, samples), as
    /// `pathwave info` prints it; None for a plain image.
    #[getter]
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(p) = self.part(py)? else {
            return Ok(None);
        };
        let text = serde_json::to_string(&p.info).map_err(|e| bad_arg("info", e))?;
        Ok(Some(py.import("json")?.call_method1("loads", (text,))?))
    }

    /// The exact per-pixel sums of the samples, 32.32 fixed point, uint64 (H, W, 3): equal
    /// renders have equal sums, bit for bit. None for a plain image.
    #[getter]
    fn sums<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(s) = &self.sums else {
            return Ok(None);
        };
        let flat: Vec<u64> = s.sums.iter().flatten().copied().collect();
        let a = PyArray1::from_vec(py, flat);
        Ok(Some(
            a.reshape([s.height as usize, s.width as usize, 3])?
                .into_any(),
        ))
    }

    /// Samples START, END of every pixel that the image holds (None for a plain image).
    #[getter]
    fn samples(&self) -> PyResult<Option<(u32, u32)>> {
        let info = self.info.lock().map_err(poisoned)?;
        Ok(info.as_ref().map(|i| (i.samples[0], i.samples[1])))
    }

    /// Writes the image as the CLI does: `.exr` linear (a render's is a part, with its sums
    /// and AOVs, that `pathwave merge` takes), `.png` sRGB after `exposure` (2^EV) and
    /// `tonemap` ("pbr-neutral" or "clamp").
    #[pyo3(signature = (path, tonemap = "pbr-neutral", exposure = 0.0))]
    fn save(&self, py: Python<'_>, path: PathBuf, tonemap: &str, exposure: f64) -> PyResult<()> {
        let t = self::tonemap(tonemap)?;
        if !exposure.is_finite() {
            return Err(bad_arg("exposure", format!("{exposure} is not finite")));
        }
        save_to(self, py, &path, t, exposure as f32)
    }

    /// The image denoised by Intel Open Image Denoise (the `pyoidn` package, `pip install
    /// pyoidn`): a new float32 array (H, W, 3). With `aovs` (the default) it is fed the albedo
    /// and normal AOVs, noise-free means (`clean_aux`), and refuses a render that kept neither;
    /// `aovs=False` filters the colour alone. Refused with ImportError where pyoidn is missing.
    #[pyo3(signature = (aovs = true))]
    fn denoise<'py>(&self, py: Python<'py>, aovs: bool) -> PyResult<Bound<'py, PyAny>> {
        let oidn = py.import("pyoidn").map_err(|e| {
            pyo3::exceptions::PyImportError::new_err(format!(
                "Image.denoise needs Intel Open Image Denoise's Python package: pip install \
                 pyoidn ({e})"
            ))
        })?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("hdr", true)?;
        if !aovs {
            return oidn.call_method("denoise", (self.rgb.bind(py),), Some(&kwargs));
        }
        let kept = self.aovs()?;
        if !(kept.iter().any(|a| a == "albedo") && kept.iter().any(|a| a == "normal")) {
            return Err(bad_arg(
                "denoise",
                "needs the albedo and normal AOVs: render with aovs=(\"albedo\", \"normal\") \
                 or more, or denoise(aovs=False)",
            ));
        }
        kwargs.set_item("clean_aux", true)?;
        let args = (
            self.rgb.bind(py),
            self.aov(py, "albedo")?,
            self.aov(py, "normal")?,
        );
        oidn.call_method("denoise", args, Some(&kwargs))
    }

    /// The image tone-mapped as a PNG (notebooks show it).
    fn _repr_png_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let film = self.film(py)?;
        let bytes = crate::compare::png_bytes(&film, 0.0, Tonemap::PbrNeutral)?;
        Ok(PyBytes::new(py, &bytes))
    }

    #[pyo3(signature = (dtype = None, copy = None))]
    fn __array__<'py>(
        &self,
        py: Python<'py>,
        dtype: Option<&Bound<'py, PyAny>>,
        copy: Option<bool>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let np = py.import("numpy")?;
        let a = self.rgb.bind(py).as_any().clone();
        let kwargs = PyDict::new(py);
        kwargs.set_item("dtype", dtype)?;
        kwargs.set_item("copy", copy.unwrap_or(false))?;
        match copy {
            Some(true) => np.call_method("array", (a,), Some(&kwargs)),
            _ => np.call_method("asarray", (a, dtype), None),
        }
    }

    fn __repr__(&self) -> PyResult<String> {
        let samples = match self.samples()? {
            Some((a, b)) => format!("range({a}, {b})"),
            None => "None".into(),
        };
        Ok(format!(
            "Image({}x{}, samples={samples}, aovs={:?})",
            self.width,
            self.height,
            self.aovs()?
        ))
    }
}

/// Reads an EXR: a part (from a render, `Image.save` or `pathwave merge`) with its sums and
/// AOVs, or any other RGB EXR as a plain image.
#[pyfunction]
pub fn read(py: Python<'_>, path: PathBuf) -> PyResult<Image> {
    if let Ok(p) = py.detach(|| Part::load(&path)) {
        return Image::of_part(py, p);
    }
    let film = py.detach(|| Film::load_exr(&path)).map_err(to_py)?;
    Ok(Image {
        width: film.width,
        height: film.height,
        rgb: film_array(py, film)?.unbind(),
        sums: None,
        aovs: None,
        variance: None,
        batches: None,
        stats: None,
        info: Mutex::new(None),
        source: None,
    })
}

/// Joins parts of one render (paths of EXR parts, or `Image`s from renders of sample ranges)
/// into the image one render of their union gives, bit for bit, as `pathwave merge` does; it
/// refuses parts of other scenes or settings and ranges that overlap or leave a gap. With
/// `output`, also writes the merged part there.
#[pyfunction]
#[pyo3(signature = (parts, output = None))]
pub fn merge(
    py: Python<'_>,
    parts: Vec<Bound<'_, PyAny>>,
    output: Option<PathBuf>,
) -> PyResult<Image> {
    let mut loaded = Vec::new();
    for (i, p) in parts.iter().enumerate() {
        if let Ok(img) = p.cast::<Image>() {
            let part = img.get().part(py)?.ok_or_else(|| {
                bad_arg("parts", format!("part {i} is a plain image without sums"))
            })?;
            loaded.push((PathBuf::from(format!("<image {i}>")), part));
        } else {
            let path: PathBuf = p.extract().map_err(|_| {
                bad_arg("parts", format!("part {i} is neither an Image nor a path"))
            })?;
            let part = py.detach(|| Part::load(&path)).map_err(to_py)?;
            loaded.push((path, part));
        }
    }
    let merged = py.detach(|| part::merge(loaded)).map_err(to_py)?;
    for w in &merged.warnings {
        let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
        PyErr::warn(
            py,
            &category,
            &std::ffi::CString::new(w.to_string()).unwrap_or_default(),
            1,
        )?;
    }
    if let Some(out) = &output {
        py.detach(|| merged.part.save(out)).map_err(to_py)?;
    }
    Image::of_part(py, merged.part)
}
