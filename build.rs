//! Gives the binary a build id: a hash of its sources, shaders and locked dependencies, so a
//! checkpoint can tell that it was written by the same code (samples drawn by other code differ).

use std::hash::{DefaultHasher, Hash, Hasher};
use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            files(&path, out);
        } else {
            out.push(path);
        }
    }
}

fn main() {
    let mut inputs = Vec::new();
    for dir in ["src", "shaders"] {
        println!("cargo:rerun-if-changed={dir}");
        files(Path::new(dir), &mut inputs);
    }
    for file in ["Cargo.toml", "Cargo.lock", "build.rs"] {
        println!("cargo:rerun-if-changed={file}");
        inputs.push(PathBuf::from(file));
    }
    inputs.sort();
    // SipHash with fixed keys: the same sources give the same id on any machine.
    let mut hasher = DefaultHasher::new();
    for path in &inputs {
        path.to_string_lossy().replace('\\', "/").hash(&mut hasher);
        std::fs::read(path).unwrap_or_default().hash(&mut hasher);
    }
    std::env::var("TARGET")
        .unwrap_or_default()
        .hash(&mut hasher);
    println!("cargo:rustc-env=PATHWAVE_BUILD_ID={:016x}", hasher.finish());
}
