//! Files in and out, below every other layer: OpenEXR, Radiance HDR and PNG images, writes that
//! leave no half-written file, and the build id that says which code wrote a file.

pub mod atomic;
pub mod base64;
pub mod image;

pub use atomic::{write_atomically, write_atomically_with};

/// The code that wrote a file (a hash of the sources, build.rs): samples drawn by other code
/// differ, so a checkpoint resumes only in the build that wrote it, and a pipeline cache is kept
/// apart per build.
pub const BUILD_ID: &str = env!("PATHWAVE_BUILD_ID");

/// The largest image rendered or read (2^28 pixels: a 3 GiB film), so pixel indices fit in u32.
pub const MAX_PIXELS: u64 = 1 << 28;
