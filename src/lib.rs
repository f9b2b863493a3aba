//! pathwave: the path integral of light transport, estimated by several path sampling techniques.
//!
//! A pixel value is I_j = ∫ f_j(x̄) dμ(x̄) over light paths x̄ = x0 x1 … xk (x0 on the camera, xk on an
//! emitter). Every integrator here estimates it as f(x̄)/p(x̄) with its own path pdf p.
//!
//! Conventions shared by every backend:
//! - `max_depth` counts path segments from the camera: 1 = emitters seen directly, 2 = direct lighting.
//! - Surfaces are one-sided: front = counter-clockwise winding; a back face is black but occludes
//!   (unless the glTF material is `doubleSided`, where both sides scatter and emit).
//! - Box pixel filter: a sample counts only in the pixel it falls in. Row 0 is the top.
//!
//! # Layers
//!
//! Each module uses only modules of the layers below its own (tests/layers.rs checks every
//! `crate::` path against this list), bottom first:
//!
//! 0. warning
//! 1. error
//! 2. io, wgsl, integrator, plot
//! 3. sampling
//! 4. bsdf
//! 5. scene
//! 6. bvh, film
//! 7. reference, gpu
//! 8. render, aov
//! 9. wavefront
//! 10. progressive, bench, fuzz, explain
//! 11. api
//! 12. efficiency
//!
//! The `pathwave` command line (src/main.rs, behind the default `cli` feature) stands on all
//! of them.
//!
//! What only tests, benches and examples use is behind the `testkit` feature, which they turn
//! on (Cargo.toml): `fuzz`, `sampling::chi2`, `wavefront::{bvh_check, probe}` and their stages.

#![warn(missing_docs)]
// Every unsafe block says why it is sound (clippy -D warnings holds it).
#![warn(clippy::undocumented_unsafe_blocks)]

pub mod aov;
pub mod api;
pub mod bench;
pub mod bsdf;
pub mod bvh;
pub mod efficiency;
pub mod error;
pub mod explain;
pub mod film;
#[cfg(feature = "testkit")]
pub mod fuzz;
pub mod gpu;
pub mod integrator;
pub mod io;
#[cfg(feature = "cli")]
pub mod plot;
pub mod progressive;
pub mod reference;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod warning;
pub mod wavefront;
pub mod wgsl;

pub use api::{compare, Render, RenderSettings, Renderer, Steps};
pub use error::{Error, Result};
pub use integrator::{Integrator, MaxDepth, Merging};
pub use render::Backend;
pub use sampling::SamplerKind;
pub use scene::Scene;
pub use warning::{Warning, WarningKind};
