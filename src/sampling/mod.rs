//! Random numbers and the warps that turn them into samples, each with its pdf.

#[cfg(feature = "testkit")]
pub mod chi2;
pub mod distribution;
pub mod rng;
pub mod sampler;
pub mod sobol;
pub mod warp;

pub use distribution::Distribution1D;
pub use sampler::{SampleStream, Sampler, SamplerKind, Streams};
