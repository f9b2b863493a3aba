//! Error per second (issue 36): the time each configuration needs to reach relMSE 0.05, 0.01
//! and 0.002 against a converged reference, for our estimators and backends (and samplers) and
//! for the peer, Mitsuba 3, on the same cores. `pathwave bench --efficiency` and `cargo bench
//! --bench efficiency` are thin layers over `run::run`.
//!
//! - `curve`: relMSE, the checkpoints, the log-log interpolation of the time to a threshold.
//! - `config`: one of our configurations, and the hook that applies its sampler.
//! - `scenes`: the bench's scenes and where their references come from.
//! - `reference`: the references and their relMSE floor.
//! - `peer`: Mitsuba 3 through benches/mitsuba_efficiency.py.
//! - `run`: the progressive renders and the order everything runs in.
//! - `report`: the JSON and the tables; `plot`: one log-log plot per scene.

pub mod config;
pub mod curve;
pub mod peer;
#[cfg(feature = "cli")]
pub mod plot;
pub mod reference;
pub mod report;
pub mod run;
pub mod scenes;
