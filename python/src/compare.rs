//! `pathwave.compare`: an image against a reference with the statistics `pathwave diff` uses
//! (`api::compare`), a report of the figures, and the heatmap of where they differ.

use crate::errors::{bad_arg, to_py};
use crate::image::{array_film, Image};
use pathwave::film::stats::{self, Bounds, Comparison, Variance, CHANNELS};
use pathwave::film::{heatmap, linear_to_srgb, Film, Tonemap};
use pyo3::prelude::*;
use std::path::{Path, PathBuf};

/// The PNG bytes `Film::save_with` writes for `film` (the same mapping: 2^exposure, the tone
/// map, sRGB, 8 bits).
pub fn png_bytes(film: &Film, exposure: f32, tonemap: Tonemap) -> PyResult<Vec<u8>> {
    let scale = exposure.exp2();
    let mut rgb = Vec::with_capacity(film.pixels.len() * 3);
    for p in &film.pixels {
        let c = tonemap.apply(*p * scale);
        for c in [c.x, c.y, c.z] {
            rgb.push((linear_to_srgb(c) * 255.0 + 0.5) as u8);
        }
    }
    pathwave::io::image::encode_rgb8_png(Path::new("image.png"), &rgb, film.width, film.height)
        .map_err(to_py)
}

/// An image given as an `Image`, a numpy array (H, W, 3) or the path of an EXR.
fn film_of(py: Python<'_>, v: &Bound<'_, PyAny>, name: &str) -> PyResult<Film> {
    let film = if let Ok(img) = v.cast::<Image>() {
        img.get().film(py)?
    } else if let Ok(path) = v.extract::<PathBuf>() {
        py.detach(|| Film::load_exr(&path)).map_err(to_py)?
    } else {
        array_film(v, name)?
    };
    if let Some(i) = film.pixels.iter().position(|p| !p.is_finite()) {
        return Err(bad_arg(
            name,
            format!(
                "pixel ({}, {}) is not finite ({:?})",
                i as u32 % film.width,
                i as u32 / film.width,
                film.pixels[i]
            ),
        ));
    }
    Ok(film)
}

/// A variance: given (an array, a path, or an `Image` made with `variance=True`), or else
/// that of `image` where it is an `Image` with one, or `NAME_var.exr` beside an image given
/// as `NAME.exr`, as `pathwave diff` finds it.
fn variance_of(
    py: Python<'_>,
    given: Option<&Bound<'_, PyAny>>,
    image: &Bound<'_, PyAny>,
    batches: Option<u32>,
    name: &str,
) -> PyResult<Option<Variance>> {
    let with_batches = |mut v: Variance| {
        if batches.is_some() {
            v.batches = batches;
        }
        v
    };
    let Some(g) = given else {
        if let Ok(img) = image.cast::<Image>() {
            return Ok(img.get().variance_of(py)?.map(with_batches));
        }
        let Ok(path) = image.extract::<PathBuf>() else {
            return Ok(None);
        };
        let stem = path.file_stem().unwrap_or_default().to_string_lossy();
        let beside = path.with_file_name(format!("{stem}_var.exr"));
        if !beside.is_file() {
            return Ok(None);
        }
        let v = py.detach(|| Variance::load(&beside)).map_err(to_py)?;
        return Ok(Some(with_batches(v)));
    };
    if let Ok(img) = g.cast::<Image>() {
        return match img.get().variance_of(py)? {
            Some(v) => Ok(Some(with_batches(v))),
            None => Err(bad_arg(name, "the image has no variance")),
        };
    }
    if let Ok(path) = g.extract::<PathBuf>() {
        let v = py.detach(|| Variance::load(&path)).map_err(to_py)?;
        return Ok(Some(with_batches(v)));
    }
    let film = array_film(g, name)?;
    if film
        .pixels
        .iter()
        .any(|p| !p.is_finite() || p.min_element() < 0.0)
    {
        return Err(bad_arg(name, "must be finite and non-negative"));
    }
    Ok(Some(Variance { film, batches }))
}

/// What `compare` found: per channel (R, G, B) the ratio of image means, the worst 16×16 block
/// error and where, the relative MSE, and with a reference variance the per-pixel z-test;
/// `failures` lists each bound broken (as `pathwave diff` words it) and `passed` is True when
/// there is none. `bool(report)` is `passed`; `str(report)` is `pathwave diff`'s report.
#[pyclass(module = "pathwave", frozen)]
pub struct Report {
    c: Comparison,
    #[pyo3(get)]
    failures: Vec<String>,
}

/// R, G, B as a Python tuple.
fn triple<T: Copy>(v: [T; 3]) -> (T, T, T) {
    (v[0], v[1], v[2])
}

#[pymethods]
impl Report {
    /// True when every bound given holds.
    #[getter]
    fn passed(&self) -> bool {
        self.failures.is_empty()
    }

    /// mean(candidate) / mean(reference) per channel.
    #[getter]
    fn mean_ratio(&self) -> (f64, f64, f64) {
        triple(self.c.mean_ratio)
    }

    /// The largest |mean ratio − 1| and its channel ("R", "G" or "B").
    #[getter]
    fn mean_error(&self) -> (f64, &'static str) {
        let (e, c) = self.c.mean_error();
        (e, CHANNELS[c])
    }

    /// Per channel, the worst relative error of a 16×16 block mean.
    #[getter]
    fn block_error(&self) -> (f64, f64, f64) {
        triple(self.c.block_error)
    }

    /// Per channel, the top-left pixel (x, y) of its worst block.
    #[getter]
    fn block_at(&self) -> ((u32, u32), (u32, u32), (u32, u32)) {
        triple(self.c.block_at)
    }

    /// The worst block over channels: (error, channel, (x, y) of its top-left pixel).
    #[getter]
    fn worst_block(&self) -> (f64, &'static str, (u32, u32)) {
        let (e, c, at) = self.c.worst_block();
        (e, CHANNELS[c], at)
    }

    /// Per channel, mean over pixels of (a − b)² / (b² + 0.01).
    #[getter]
    fn relative_mse(&self) -> (f64, f64, f64) {
        triple(self.c.relative_mse)
    }

    /// The z-test (None without a reference variance): alpha, tested, outside,
    /// fraction_outside, p_value, worst (x, y, channel), worst_z.
    #[getter]
    fn z_test<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(z) = &self.c.z_test else {
            return Ok(None);
        };
        let d = pyo3::types::PyDict::new(py);
        d.set_item("alpha", z.alpha)?;
        d.set_item("tested", z.tested)?;
        d.set_item("outside", z.outside)?;
        d.set_item("fraction_outside", z.fraction_outside)?;
        d.set_item("p_value", z.p_value)?;
        d.set_item("worst", (z.worst.0, z.worst.1, CHANNELS[z.worst.2]))?;
        d.set_item("worst_z", z.worst_z)?;
        Ok(Some(d.into_any()))
    }

    fn __bool__(&self) -> bool {
        self.passed()
    }

    fn __str__(&self) -> String {
        let mut s = self.c.report();
        for f in &self.failures {
            s += &format!("\nDIFFERS: {f}");
        }
        if self.failures.is_empty() {
            s += "\nagree: every bound given holds";
        }
        s
    }

    fn __repr__(&self) -> String {
        format!(
            "Report(passed={}, failures={:?})",
            self.passed(),
            self.failures
        )
    }
}

/// The films, variances and bounds of a comparison, from `compare`'s arguments.
struct Inputs {
    a: Film,
    b: Film,
    var_a: Option<Variance>,
    var_b: Option<Variance>,
    bounds: Bounds,
}

impl Inputs {
    /// The figures and the bounds they break, as `pathwave diff` computes them.
    fn compare(&self) -> (Comparison, Vec<String>) {
        let alpha = self.bounds.alpha.unwrap_or(0.01);
        let (va, vb) = (self.var_a.as_ref(), self.var_b.as_ref());
        let c = stats::compare_with(&self.a, &self.b, va, vb, alpha);
        let failures = c.failures(&self.bounds);
        (c, failures)
    }
}

/// `compare`'s keyword bounds.
struct Limits {
    max_mean_err: Option<f64>,
    max_block_err: Option<f64>,
    max_rel_mse: Option<f64>,
    alpha: f64,
    max_outside: Option<f64>,
}

/// `compare`'s images and their variances.
struct Given<'a, 'py> {
    candidate: &'a Bound<'py, PyAny>,
    reference: &'a Bound<'py, PyAny>,
    candidate_variance: Option<&'a Bound<'py, PyAny>>,
    reference_variance: Option<&'a Bound<'py, PyAny>>,
    batches: Option<u32>,
}

fn check_limits(l: &Limits) -> PyResult<()> {
    if !(l.alpha > 0.0 && l.alpha < 1.0) {
        return Err(bad_arg(
            "alpha",
            format!("must lie between 0 and 1 (got {})", l.alpha),
        ));
    }
    for (name, v) in [
        ("max_mean_err", l.max_mean_err),
        ("max_block_err", l.max_block_err),
        ("max_rel_mse", l.max_rel_mse),
        ("max_outside", l.max_outside),
    ] {
        if v.is_some_and(|v| v.is_nan() || v < 0.0) {
            return Err(bad_arg(name, "must be a non-negative number"));
        }
    }
    Ok(())
}

fn inputs(py: Python<'_>, g: &Given, l: Limits) -> PyResult<Inputs> {
    check_limits(&l)?;
    let a = film_of(py, g.candidate, "candidate")?;
    let b = film_of(py, g.reference, "reference")?;
    if (a.width, a.height) != (b.width, b.height) {
        return Err(bad_arg(
            "reference",
            format!(
                "image sizes differ: the candidate is {}x{}, the reference {}x{}",
                a.width, a.height, b.width, b.height
            ),
        ));
    }
    let var_b = variance_of(
        py,
        g.reference_variance,
        g.reference,
        g.batches,
        "reference_variance",
    )?;
    let var_a = variance_of(
        py,
        g.candidate_variance,
        g.candidate,
        None,
        "candidate_variance",
    )?;
    for (v, name) in [
        (&var_a, "candidate_variance"),
        (&var_b, "reference_variance"),
    ] {
        if let Some(v) = v {
            if (v.film.width, v.film.height) != (a.width, a.height) {
                let (w, h) = (v.film.width, v.film.height);
                return Err(bad_arg(
                    name,
                    format!("is {w}x{h}, the images {}x{}", a.width, a.height),
                ));
            }
        }
    }
    let bounds = Bounds {
        max_rel_mse: l.max_rel_mse,
        max_mean_err: l.max_mean_err,
        max_block_err: l.max_block_err,
        alpha: var_b.as_ref().map(|_| l.alpha),
        max_outside: l.max_outside,
    };
    Ok(Inputs {
        a,
        b,
        var_a,
        var_b,
        bounds,
    })
}

/// Compares `candidate` with `reference` (each an `Image`, a numpy array (H, W, 3) or an EXR
/// path) as `pathwave diff` does, and holds the figures to the bounds given (None: not
/// checked). With `reference_variance` (an array, an EXR path, or an `Image` rendered with
/// `variance=True`; found as NAME_var.exr beside a reference NAME.exr, or in an `Image` that
/// has one) the per-pixel z-test is a bound too, at family-wise false-alarm rate `alpha`, or,
/// with `max_outside`, a bound on the fraction of pixel-channels outside it;
/// `candidate_variance` (found the same ways) adds the candidate's own noise to the test.
/// `reference_batches`: the batches the reference variance was estimated from (its degrees
/// of freedom; None: read from the file, else taken as exact).
#[pyfunction]
#[pyo3(signature = (candidate, reference, reference_variance = None, *, max_mean_err = None,
    max_block_err = None, max_rel_mse = None, alpha = 0.01, max_outside = None,
    reference_batches = None, candidate_variance = None))]
// Python's keyword arguments, one each.
#[allow(clippy::too_many_arguments)]
pub fn compare(
    py: Python<'_>,
    candidate: &Bound<'_, PyAny>,
    reference: &Bound<'_, PyAny>,
    reference_variance: Option<&Bound<'_, PyAny>>,
    max_mean_err: Option<f64>,
    max_block_err: Option<f64>,
    max_rel_mse: Option<f64>,
    alpha: f64,
    max_outside: Option<f64>,
    reference_batches: Option<u32>,
    candidate_variance: Option<&Bound<'_, PyAny>>,
) -> PyResult<Report> {
    let limits = Limits {
        max_mean_err,
        max_block_err,
        max_rel_mse,
        alpha,
        max_outside,
    };
    let given = Given {
        candidate,
        reference,
        candidate_variance,
        reference_variance,
        batches: reference_batches,
    };
    let i = inputs(py, &given, limits)?;
    let (c, failures) = py.detach(|| i.compare());
    Ok(Report { c, failures })
}

/// Writes a false-colour PNG of where `candidate` and `reference` differ (viridis: dark is 0,
/// yellow the top of the scale), at least 512 pixels across, and returns what it shows and
/// the top of its scale: (label, top). The variances are found as `compare` finds them.
#[pyfunction]
#[pyo3(signature = (candidate, reference, path, reference_variance = None, alpha = 0.01,
    candidate_variance = None))]
pub fn write_heatmap(
    py: Python<'_>,
    candidate: &Bound<'_, PyAny>,
    reference: &Bound<'_, PyAny>,
    path: PathBuf,
    reference_variance: Option<&Bound<'_, PyAny>>,
    alpha: f64,
    candidate_variance: Option<&Bound<'_, PyAny>>,
) -> PyResult<(String, f64)> {
    let limits = Limits {
        max_mean_err: None,
        max_block_err: None,
        max_rel_mse: None,
        alpha,
        max_outside: None,
    };
    let given = Given {
        candidate,
        reference,
        candidate_variance,
        reference_variance,
        batches: None,
    };
    let i = inputs(py, &given, limits)?;
    let (c, _) = i.compare();
    // The CLI's error and colours (film::heatmap), without its drawn legend.
    let (values, label, top) = heatmap::errors(&i.a, &i.b, i.var_a.as_ref(), i.var_b.as_ref(), &c);
    let (w, h) = (i.a.width, i.a.height);
    let scale = (512 / w.max(h)).max(1);
    let (iw, ih) = (w * scale, h * scale);
    let mut rgb = Vec::with_capacity((iw * ih * 3) as usize);
    for y in 0..ih {
        for x in 0..iw {
            let v = values[((y / scale) * w + x / scale) as usize];
            rgb.extend_from_slice(&heatmap::color(v / top));
        }
    }
    pathwave::io::image::write_rgb8_png(&path, &rgb, iw, ih).map_err(to_py)?;
    Ok((label, top))
}

/// Writes an image (an `Image`, a numpy array (H, W, 3) or an EXR path) as `Image.save`
/// does: an EXR (linear) or a PNG. For `pathwave.testing`'s failure images.
#[pyfunction]
pub fn save_array(py: Python<'_>, image: &Bound<'_, PyAny>, path: PathBuf) -> PyResult<()> {
    let film = film_of(py, image, "image")?;
    py.detach(|| film.save_with(&path, 0.0, Tonemap::PbrNeutral))
        .map_err(to_py)
}
