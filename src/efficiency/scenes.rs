//! The scenes of the error-per-second bench (issue 36) and where each one's reference comes
//! from: a Mitsuba 3 reference of the repository where one exists at the bench's settings,
//! otherwise a long pathwave render.

use crate::integrator::Integrator;
use crate::scene::{EnvironmentMap, Scene};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// Where a scene's converged image comes from.
#[derive(Clone, Debug)]
pub enum ReferencePlan {
    /// A Mitsuba 3 reference of max depth 8 at 256×256: `NAME.exr` with its variance
    /// `NAME_var.exr` (box-downsampled to the bench's size where 256 is a multiple of it).
    Mitsuba {
        /// `NAME.exr`.
        exr: PathBuf,
        /// Its samples per pixel.
        spp: u32,
    },
    /// A pathwave render in 16 batches (for the variance of its mean), cached.
    Ours {
        /// Its estimator.
        integrator: Integrator,
        /// Its samples per pixel.
        spp: u32,
    },
}

/// One scene of the bench.
#[derive(Clone, Debug)]
pub struct BenchScene {
    /// Its name in the tables, plots and file names.
    pub name: String,
    /// The glTF file.
    pub path: PathBuf,
    /// An equirectangular environment map around it, where it has one.
    pub environment: Option<PathBuf>,
    /// The scene already loaded (a scene given on the command line with its lights), instead
    /// of `path` and `environment`.
    pub loaded: Option<Scene>,
    /// Its reference.
    pub reference: ReferencePlan,
    /// Why the scene is missing (a sample model outside the repository): printed as a skip.
    pub missing: Option<String>,
}

/// The triangles of the big sphere scene.
pub const SPHERE_TRIANGLES: u32 = 1_000_000;

/// The bench's scenes, with the repository at `root` and generated files under `cache`: the
/// Cornell box, glass_mirror, sky and caustic_mirror (with their Mitsuba references in
/// tests/data/reference), the lamp, DamagedHelmet under the sky (from ../shared/gltf-samples,
/// where it is) and the Cornell box with a 1M-triangle sphere.
pub fn default_scenes(root: &Path, cache: &Path) -> Vec<BenchScene> {
    let refs = root.join("tests/data/reference");
    let mitsuba = |name: &str, spp| ReferencePlan::Mitsuba {
        exr: refs.join(format!("{name}_path_d8.exr")),
        spp,
    };
    let ours = |integrator, spp| ReferencePlan::Ours { integrator, spp };
    let scene = |name: &str, path: PathBuf, environment: Option<PathBuf>, reference| BenchScene {
        name: name.into(),
        missing: (!path.is_file()).then(|| format!("{} is not there", path.display())),
        path,
        environment,
        loaded: None,
        reference,
    };
    let sky = refs.join("sky_env.exr");
    let helmet = root.join("../shared/gltf-samples/DamagedHelmet/glTF-Binary/DamagedHelmet.glb");
    let sphere = cache.join(format!("sphere_{SPHERE_TRIANGLES}.gltf"));
    vec![
        scene(
            "cornell",
            root.join("scenes/cornell.gltf"),
            None,
            mitsuba("cornell", 16384),
        ),
        scene(
            "glass_mirror",
            refs.join("glass_mirror.gltf"),
            None,
            mitsuba("glass_mirror", 4096),
        ),
        scene(
            "sky",
            refs.join("sky.gltf"),
            Some(sky.clone()),
            mitsuba("sky", 4096),
        ),
        scene(
            "caustic_mirror",
            root.join("tests/data/scenes/caustic_mirror.gltf"),
            None,
            mitsuba("caustic_mirror", 4096),
        ),
        scene(
            "lamp",
            root.join("scenes/lamp.gltf"),
            None,
            ours(Integrator::Bdpt, 1024),
        ),
        scene(
            "DamagedHelmet_sky",
            helmet,
            Some(sky),
            ours(Integrator::Path, 1024),
        ),
        BenchScene {
            missing: None,
            ..scene(
                "cornell_sphere_1m",
                sphere,
                None,
                ours(Integrator::Path, 1024),
            )
        },
    ]
}

/// Loads `s` at `size`², lit by its environment; the 1M-sphere scene is written first where it
/// is not there yet.
pub fn load(s: &BenchScene, root: &Path, size: u32) -> Result<Scene> {
    if let Some(scene) = &s.loaded {
        let mut scene = scene.clone();
        scene.set_resolution(size, size)?;
        return Ok(scene);
    }
    if let Some(why) = &s.missing {
        return Err(Error::Settings(why.clone()));
    }
    if !s.path.is_file() && s.name == "cornell_sphere_1m" {
        let dir = s.path.parent().unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).map_err(|cause| Error::Write {
            path: dir.to_path_buf(),
            cause,
        })?;
        let cornell = root.join("scenes/cornell.gltf");
        crate::scene::generate::cornell_with_sphere(&cornell, dir, SPHERE_TRIANGLES)?;
    }
    let mut scene = Scene::load_sized(&s.path, size, size)?;
    if let Some(env) = &s.environment {
        let (map, warning) = EnvironmentMap::load(env, 1.0, 0.0)?;
        scene.warnings.extend(warning);
        scene.set_environment_map(map)?;
    }
    Ok(scene)
}

/// Why the peer's translator cannot render `scene` as we do, where it cannot: it carries
/// meshes, Lambertian materials, emission and punctual lights, and an environment only as the
/// constant white of a scene without emitters (benches/mitsuba_efficiency.py refuses the
/// materials the translator does not convert exactly itself).
pub fn peer_refusal(scene: &Scene) -> Option<String> {
    let e = &scene.emitters;
    let env = e.environment.as_ref()?;
    if env.map.is_some() {
        return Some("an environment map, which the translator does not carry".into());
    }
    let own_emitters = !e.triangles.is_empty() || !e.punctual.is_empty();
    (own_emitters || env.radiance != glam::Vec3::ONE)
        .then(|| "a constant environment the translator does not carry".into())
}
