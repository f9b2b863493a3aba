//! A structure-aware fuzzer of glTF input: seeded mutations of a scene's JSON tree and of the
//! bytes of its files, each case loaded and rendered at 8×8 with 1 sample on the CPU. A case
//! passes when it gives a finite image or a clear error, within a time bound; a panic, a hang or
//! a non-finite image is a finding, which `minimise` cuts down to the mutations that matter.
//! `tests/fuzz.rs` runs a short campaign; `cargo run --release --example fuzz` a long one.

use crate::render::{self, Integrator, RenderJob};
use crate::scene::Scene;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A scene to mutate: its glTF (JSON text, or a GLB's bytes) and the files it names, by URI.
#[derive(Clone, Debug)]
pub struct Seed {
    /// Name of the seed (for reports).
    pub name: String,
    /// The glTF itself: JSON text, or a GLB's bytes.
    pub main: Vec<u8>,
    /// (relative URI, bytes) of every external buffer and image.
    pub files: Vec<(String, Vec<u8>)>,
}

impl Seed {
    /// Reads `path` and the files its JSON names beside it; base64 data-URI buffers become
    /// files of their own, so that byte mutations reach binary data.
    pub fn read(path: &Path) -> std::io::Result<Seed> {
        let mut main = std::fs::read(path)?;
        let mut files = Vec::new();
        if let Ok(mut doc) = serde_json::from_slice::<Value>(&main) {
            let dir = path.parent().unwrap_or(Path::new("."));
            for list in ["buffers", "images"] {
                let Some(items) = doc.get_mut(list).and_then(Value::as_array_mut) else {
                    continue;
                };
                for (i, item) in items.iter_mut().enumerate() {
                    let Some(uri) = item["uri"].as_str().map(str::to_owned) else {
                        continue;
                    };
                    if let Some((_, data)) = uri.split_once(";base64,") {
                        if let Some(bytes) = decode_base64(data) {
                            let name = format!("{list}{i}.bin");
                            item["uri"] = Value::from(name.clone());
                            files.push((name, bytes));
                        }
                    } else if !uri.starts_with("data:") && !files.iter().any(|(u, _)| *u == uri) {
                        let bytes = std::fs::read(dir.join(&uri))?;
                        files.push((uri, bytes));
                    }
                }
            }
            main = serde_json::to_vec_pretty(&doc).unwrap_or(main);
        }
        Ok(Seed {
            name: path
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned(),
            main,
            files,
        })
    }

    fn is_glb(&self) -> bool {
        self.main.starts_with(b"glTF")
    }
}

/// Standard base64 (padding optional); None for anything else.
fn decode_base64(text: &str) -> Option<Vec<u8>> {
    let value = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let digits: Vec<u8> = text.bytes().filter(|&c| c != b'=').collect();
    let mut out = Vec::with_capacity(digits.len() * 3 / 4);
    for chunk in digits.chunks(4) {
        let mut n = 0u32;
        for (k, &c) in chunk.iter().enumerate() {
            n |= value(c)? << (18 - 6 * k);
        }
        out.extend_from_slice(&n.to_be_bytes()[1..chunk.len()]);
    }
    Some(out)
}

/// One change to a seed, replayable (the minimiser drops them one at a time).
#[derive(Clone, Debug, PartialEq)]
pub enum Mutation {
    /// Set the JSON value at a pointer ("/accessors/0/count").
    Set {
        /// A JSON pointer into the glTF.
        pointer: String,
        /// The value set there.
        value: Value,
    },
    /// Remove the JSON value at a pointer.
    Remove {
        /// A JSON pointer into the glTF.
        pointer: String,
    },
    /// Overwrite bytes of file `file` (0: the glTF itself; 1..: `Seed::files`) at `offset`.
    Patch {
        /// File index (0: the glTF itself; 1..: `Seed::files`).
        file: usize,
        /// Byte offset in the file.
        offset: usize,
        /// Bytes written from `offset`.
        bytes: Vec<u8>,
    },
    /// Cut file `file` to `len` bytes.
    Truncate {
        /// File index (0: the glTF itself; 1..: `Seed::files`).
        file: usize,
        /// The length it is cut to, in bytes.
        len: usize,
    },
}

/// A mutated seed, ready to write.
#[derive(Clone, Debug)]
pub struct Case {
    /// Index of the seed mutated.
    pub seed: usize,
    /// Mutations applied in order.
    pub mutations: Vec<Mutation>,
    /// The integrator the case renders with.
    pub integrator: Integrator,
}

/// splitmix64: a small generator the harness owns, so a campaign replays from its seed.
pub struct Rng(u64);

impl Rng {
    /// A generator with state `seed`.
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// A number in 0 .. n (0 when n is 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Every JSON pointer in a tree, the root's children first.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(map) => {
            for (k, child) in map {
                let p = format!("{at}/{}", k.replace('~', "~0").replace('/', "~1"));
                out.push(p.clone());
                pointers(child, p, out);
            }
        }
        Value::Array(items) => {
            for (i, child) in items.iter().enumerate() {
                let p = format!("{at}/{i}");
                out.push(p.clone());
                pointers(child, p, out);
            }
        }
        _ => {}
    }
}

/// A number as JSON: integral values as integers (glTF's indices and counts are), others as
/// floats.
fn number(x: f64) -> Value {
    if x.fract() == 0.0 && x.abs() < 9.2e18 {
        Value::from(x as i64)
    } else {
        Value::from(x)
    }
}

/// Values that break assumptions: limits of the integer types, enum codes of other kinds,
/// the wrong type altogether.
fn interesting(rng: &mut Rng, current: &Value) -> Value {
    let numbers: [f64; 20] = [
        0.0,
        -1.0,
        1.0,
        2.0,
        3.0,
        4.0,
        255.0,
        256.0,
        65535.0,
        65536.0,
        2147483647.0,
        2147483648.0,
        4294967295.0,
        4294967296.0,
        9007199254740993.0,
        1e38,
        -1e38,
        1e-38,
        0.5,
        -0.0,
    ];
    let codes = [
        5120, 5121, 5122, 5123, 5125, 5126, 0, 1, 4, 6, 34962, 34963, 9728, 10497,
    ];
    // Numbers mostly stay numbers, so that most cases get past the JSON's types.
    let kind = match current {
        Value::Number(_) if rng.below(10) < 8 => rng.below(3),
        _ => rng.below(8),
    };
    match kind {
        0 => number(*rng.pick(&numbers)),
        1 => Value::from(*rng.pick(&codes)),
        2 => match current {
            Value::Number(n) => {
                let x = n.as_f64().unwrap_or(0.0);
                number(match rng.below(4) {
                    0 => x + 1.0,
                    1 => x - 1.0,
                    2 => x * 2.0 + 1.0,
                    _ => -x,
                })
            }
            _ => Value::from(rng.below(8) as u64),
        },
        3 => Value::from(*rng.pick(&[
            "",
            "VEC3",
            "SCALAR",
            "MAT4",
            "BLEND",
            "MASK",
            "KHR_materials_unlit",
            "x",
        ])),
        4 => Value::Null,
        5 => Value::Bool(rng.below(2) == 0),
        6 => Value::Array(vec![current.clone(), current.clone()]),
        _ => Value::Object(serde_json::Map::new()),
    }
}

/// 1 to 4 random mutations of `seed`.
pub fn mutate(rng: &mut Rng, seed: &Seed) -> Vec<Mutation> {
    let doc: Option<Value> = if seed.is_glb() {
        None
    } else {
        serde_json::from_slice(&seed.main).ok()
    };
    let mut ptrs = Vec::new();
    if let Some(d) = &doc {
        pointers(d, String::new(), &mut ptrs);
    }
    let files = 1 + seed.files.len();
    let len_of = |f: usize| {
        if f == 0 {
            seed.main.len()
        } else {
            seed.files[f - 1].1.len()
        }
    };
    let n = 1 + rng.below(4);
    (0..n)
        .map(|_| {
            let roll = rng.below(20);
            match (&doc, roll) {
                (Some(d), 0..=11) if !ptrs.is_empty() => {
                    let pointer = rng.pick(&ptrs).clone();
                    if rng.below(5) == 0 {
                        Mutation::Remove { pointer }
                    } else {
                        let current = d.pointer(&pointer).cloned().unwrap_or(Value::Null);
                        Mutation::Set {
                            value: interesting(rng, &current),
                            pointer,
                        }
                    }
                }
                (_, 19) => {
                    let file = rng.below(files);
                    Mutation::Truncate {
                        file,
                        len: rng.below(len_of(file) + 1),
                    }
                }
                _ => {
                    // A GLB's own bytes, or a buffer or image: words that break floats and
                    // integers, or random bytes.
                    let file = if doc.is_some() && files > 1 {
                        1 + rng.below(files - 1)
                    } else {
                        rng.below(files)
                    };
                    let words: [u32; 8] = [
                        0x7FC0_0000,
                        0x7F80_0000,
                        0xFF80_0000,
                        0xFFFF_FFFF,
                        0,
                        0x8000_0000,
                        0x0000_FFFF,
                        0x4F80_0000,
                    ];
                    let bytes = if rng.below(2) == 0 {
                        rng.pick(&words).to_le_bytes().to_vec()
                    } else {
                        (0..1 + rng.below(8))
                            .map(|_| rng.next_u64() as u8)
                            .collect()
                    };
                    let offset = rng.below(len_of(file).max(1)) & !3;
                    Mutation::Patch {
                        file,
                        offset,
                        bytes,
                    }
                }
            }
        })
        .collect()
}

/// Writes `seed` with `mutations` applied into `dir`; returns the glTF's path.
pub fn write_case(dir: &Path, seed: &Seed, mutations: &[Mutation]) -> std::io::Result<PathBuf> {
    let mut files: Vec<Vec<u8>> = std::iter::once(seed.main.clone())
        .chain(seed.files.iter().map(|(_, b)| b.clone()))
        .collect();
    let mut doc: Option<Value> = if seed.is_glb() {
        None
    } else {
        serde_json::from_slice(&seed.main).ok()
    };
    for m in mutations {
        match m {
            Mutation::Set { pointer, value } => {
                if let Some(slot) = doc.as_mut().and_then(|d| d.pointer_mut(pointer)) {
                    *slot = value.clone();
                }
            }
            Mutation::Remove { pointer } => {
                let (parent, key) = pointer.rsplit_once('/').unwrap_or(("", pointer));
                let key = key.replace("~1", "/").replace("~0", "~");
                match doc.as_mut().and_then(|d| d.pointer_mut(parent)) {
                    Some(Value::Object(map)) => {
                        map.remove(&key);
                    }
                    Some(Value::Array(items)) => {
                        if let Ok(i) = key.parse::<usize>() {
                            if i < items.len() {
                                items.remove(i);
                            }
                        }
                    }
                    _ => {}
                }
            }
            Mutation::Patch {
                file,
                offset,
                bytes,
            } => {
                if let Some(f) = files.get_mut(*file) {
                    for (k, b) in bytes.iter().enumerate() {
                        if let Some(slot) = f.get_mut(offset + k) {
                            *slot = *b;
                        }
                    }
                }
            }
            Mutation::Truncate { .. } => {}
        }
    }
    if let Some(d) = &doc {
        files[0] = serde_json::to_vec_pretty(d).unwrap_or_default();
    }
    // Truncations last, so that they cut the JSON text too.
    for m in mutations {
        if let Mutation::Truncate { file, len } = m {
            if let Some(f) = files.get_mut(*file) {
                f.truncate(*len);
            }
        }
    }
    let ext = if seed.is_glb() { "glb" } else { "gltf" };
    let main = dir.join(format!("case.{ext}"));
    std::fs::write(&main, &files[0])?;
    for ((uri, _), bytes) in seed.files.iter().zip(&files[1..]) {
        let path = dir.join(uri);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::write(path, bytes)?;
    }
    Ok(main)
}

/// What a case did.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Loaded and rendered a finite image.
    Rendered,
    /// Refused with this message.
    Refused(String),
    /// A finding: a panic, a non-finite image, an empty message.
    Failed(String),
}

/// Loads `path` at 8×8 and renders 1 sample per pixel on the CPU with `integrator`.
pub fn run(path: &Path, integrator: Integrator) -> Outcome {
    let result = std::panic::catch_unwind(|| -> crate::Result<bool> {
        let scene = Scene::load_sized(path, 8, 8)?;
        let bvh = render::build_bvh(&scene);
        let settings = RenderJob {
            integrator,
            spp: 1,
            max_depth: 4,
            seed: 1,
            first_sample: 0,
            ..Default::default()
        };
        let r = render::render_cpu(&scene, &bvh, &settings, &|_| {})?;
        Ok(r.film.pixels.iter().all(|p| p.is_finite()))
    });
    match result {
        Ok(Ok(true)) => Outcome::Rendered,
        Ok(Ok(false)) => Outcome::Failed("the image has a non-finite pixel".into()),
        Ok(Err(e)) => {
            let message = e.to_string();
            if message.trim().is_empty() {
                Outcome::Failed("an error without a message".into())
            } else {
                Outcome::Refused(message)
            }
        }
        Err(panic) => Outcome::Failed(format!(
            "panicked: {}",
            panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default()
        )),
    }
}

/// Runs a case in a thread of its own with a time bound: past it, a finding (the thread is
/// left behind; the campaign stops there).
pub fn run_bounded(path: &Path, integrator: Integrator, bound: Duration) -> (Outcome, Duration) {
    let (tx, rx) = std::sync::mpsc::channel();
    let p = path.to_path_buf();
    let start = Instant::now();
    std::thread::spawn(move || {
        let _ = tx.send(run(&p, integrator));
    });
    match rx.recv_timeout(bound) {
        Ok(o) => (o, start.elapsed()),
        Err(_) => (
            Outcome::Failed(format!("took more than {} s", bound.as_secs_f64())),
            start.elapsed(),
        ),
    }
}

/// The fewest of `case`'s mutations (dropping one at a time) that still fail.
pub fn minimise(dir: &Path, seed: &Seed, case: &Case, bound: Duration) -> Vec<Mutation> {
    let mut kept = case.mutations.clone();
    let mut i = 0;
    while i < kept.len() && kept.len() > 1 {
        let mut fewer = kept.clone();
        fewer.remove(i);
        let still = write_case(dir, seed, &fewer)
            .map(|p| {
                matches!(
                    run_bounded(&p, case.integrator, bound).0,
                    Outcome::Failed(_)
                )
            })
            .unwrap_or(false);
        if still {
            kept = fewer;
        } else {
            i += 1;
        }
    }
    kept
}

/// The bundled scenes and models under the crate's folder: the fuzzer's seeds.
pub fn bundled_seeds(root: &Path) -> Vec<Seed> {
    let mut paths = Vec::new();
    for dir in ["scenes", "tests/data/scenes", "tests/data/models"] {
        collect(&root.join(dir), &mut paths);
    }
    paths.sort();
    paths.iter().filter_map(|p| Seed::read(p).ok()).collect()
}

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            collect(&p, out);
        } else if p.extension().is_some_and(|x| x == "gltf" || x == "glb") {
            out.push(p);
        }
    }
}
