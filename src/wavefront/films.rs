//! The films over storage buffers: the film (every integrator's per-pixel sums, 32.32 fixed
//! point) and the AOV film are each split by pixel ranges over as many storage buffers as the
//! image needs, none over the device's `maxStorageBufferRange` (lavapipe: 128 MiB, 5.6 M film
//! pixels). A pixel never straddles two buffers. The buffers' bindings and the WGSL functions
//! that reach a pixel's words through them are generated here, from the same numbers.

/// A film pixel: three channels of 32.32 fixed point, as u32 word pairs.
pub const FILM_PIXEL_WORDS: u32 = 6;
/// Bytes of a film pixel.
pub const FILM_PIXEL_BYTES: u64 = FILM_PIXEL_WORDS as u64 * 4;
/// An AOV film pixel: `AOV_CHANNELS` signed 32.32 fixed-point word pairs (aov.wgsl).
pub const AOV_PIXEL_WORDS: u32 = 2 * crate::film::part::AOV_CHANNELS as u32;
/// Bytes of an AOV film pixel.
pub const AOV_PIXEL_BYTES: u64 = AOV_PIXEL_WORDS as u64 * 4;

/// Film buffers of each film at most: the binding names below (the device's storage-buffer
/// limit, `gpu::pipeline::MAX_BINDINGS`, allows fewer in all).
pub const MAX_FILM_BUFFERS: usize = 32;

/// The WGSL names of the film's buffers, in order.
const FILM_NAMES: [&str; MAX_FILM_BUFFERS] = [
    "film0", "film1", "film2", "film3", "film4", "film5", "film6", "film7", "film8", "film9",
    "film10", "film11", "film12", "film13", "film14", "film15", "film16", "film17", "film18",
    "film19", "film20", "film21", "film22", "film23", "film24", "film25", "film26", "film27",
    "film28", "film29", "film30", "film31",
];

/// The WGSL names of the AOV film's buffers, in order.
const AOV_NAMES: [&str; MAX_FILM_BUFFERS] = [
    "aov_film0",
    "aov_film1",
    "aov_film2",
    "aov_film3",
    "aov_film4",
    "aov_film5",
    "aov_film6",
    "aov_film7",
    "aov_film8",
    "aov_film9",
    "aov_film10",
    "aov_film11",
    "aov_film12",
    "aov_film13",
    "aov_film14",
    "aov_film15",
    "aov_film16",
    "aov_film17",
    "aov_film18",
    "aov_film19",
    "aov_film20",
    "aov_film21",
    "aov_film22",
    "aov_film23",
    "aov_film24",
    "aov_film25",
    "aov_film26",
    "aov_film27",
    "aov_film28",
    "aov_film29",
    "aov_film30",
    "aov_film31",
];

/// One film split by pixel ranges: buffer `b` holds pixels `b·buffer_pixels ..` up to
/// `buffer_pixels` of them (the last one the rest).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Split {
    /// The image's pixels.
    pub pixels: u32,
    /// Pixels in each buffer but the last (≥ 1).
    pub buffer_pixels: u32,
    /// Bytes of a pixel.
    pub pixel_bytes: u64,
}

impl Split {
    /// `pixels` pixels of `pixel_bytes` bytes, at most `buffer_pixels` (≥ 1) to a buffer.
    pub fn new(pixels: u32, buffer_pixels: u64, pixel_bytes: u64) -> Split {
        Split {
            pixels,
            buffer_pixels: buffer_pixels.clamp(1, pixels.max(1) as u64) as u32,
            pixel_bytes,
        }
    }

    /// How many buffers the film takes (at least one, for an empty film too).
    pub fn buffers(&self) -> usize {
        (self.pixels.div_ceil(self.buffer_pixels) as usize).max(1)
    }

    /// The pixels of buffer `b`.
    pub fn range(&self, b: usize) -> std::ops::Range<u32> {
        let start = (b as u64 * self.buffer_pixels as u64).min(self.pixels as u64) as u32;
        start..(start + self.buffer_pixels).min(self.pixels)
    }

    /// Bytes of buffer `b` (16 for an empty one: a binding needs a buffer).
    pub fn bytes(&self, b: usize) -> u64 {
        (self.range(b).len() as u64 * self.pixel_bytes).max(16)
    }
}

/// Both films of a render: the film and, where the render sums them, the AOVs (else one
/// placeholder buffer, which the shaders declare but never touch).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Films {
    /// Every integrator's film (shared/film.wgsl).
    pub film: Split,
    /// The AOVs' sums (aov.wgsl).
    pub aov: Split,
}

impl Films {
    /// The films of an image of `pixels` pixels, at most `buffer_pixels` to a buffer (each
    /// film also at most what `max_buffer_bytes` hold); `aovs`: the AOV film is the image's.
    pub fn new(pixels: u32, max_buffer_bytes: u64, buffer_pixels: Option<u32>, aovs: bool) -> Self {
        Films::split(pixels, pixels, max_buffer_bytes, buffer_pixels, aovs)
    }

    /// `new` with a film of `regions` films of the image one after another (adaptive
    /// sampling's, `film::adaptive::regions`); an error where they pass 2^32 pixels.
    pub fn with_regions(
        pixels: u32,
        regions: u32,
        max_buffer_bytes: u64,
        buffer_pixels: Option<u32>,
        aovs: bool,
    ) -> crate::Result<Self> {
        let film = pixels.checked_mul(regions).ok_or_else(|| {
            crate::Error::Settings(format!(
                "adaptive sampling keeps {regions} films of the image's {pixels} pixels, more \
                 than the wavefront indexes (2^32 pixels): render a smaller image"
            ))
        })?;
        Ok(Films::split(
            film,
            pixels,
            max_buffer_bytes,
            buffer_pixels,
            aovs,
        ))
    }

    fn split(
        film_pixels: u32,
        pixels: u32,
        max_buffer_bytes: u64,
        buffer_pixels: Option<u32>,
        aovs: bool,
    ) -> Self {
        let cap = |pixel_bytes: u64| {
            let device = max_buffer_bytes / pixel_bytes;
            buffer_pixels.map_or(device, |p| (p as u64).min(device))
        };
        let aov_pixels = if aovs { pixels } else { 0 };
        Films {
            film: Split::new(film_pixels, cap(FILM_PIXEL_BYTES), FILM_PIXEL_BYTES),
            aov: Split::new(aov_pixels, cap(AOV_PIXEL_BYTES), AOV_PIXEL_BYTES),
        }
    }

    /// One buffer each, for `pixels` pixels without AOVs: the films of kernels that never
    /// touch them (the probe, the BVH check, the shader tests).
    pub fn single(pixels: u32) -> Films {
        Films::new(pixels, u64::MAX, None, false)
    }

    /// Storage buffers the two films take.
    pub fn buffers(&self) -> usize {
        self.film.buffers() + self.aov.buffers()
    }

    /// The WGSL names of the film's buffers, then the AOV film's, in binding order.
    pub fn names(&self) -> impl Iterator<Item = &'static str> {
        let film = FILM_NAMES[..self.film.buffers().min(MAX_FILM_BUFFERS)].iter();
        let aov = AOV_NAMES[..self.aov.buffers().min(MAX_FILM_BUFFERS)].iter();
        film.chain(aov).copied()
    }

    /// Whether every buffer has a binding name (`MAX_FILM_BUFFERS` per film).
    pub fn named(&self) -> bool {
        self.film.buffers() <= MAX_FILM_BUFFERS && self.aov.buffers() <= MAX_FILM_BUFFERS
    }

    /// The WGSL constants and functions that reach a pixel's words: `film_atomic_add`,
    /// `film_atomic_load` and `film_compare_exchange` (shared/film.wgsl), `aov_load` and
    /// `aov_store` (aov.wgsl), each taking the pixel and the word within it.
    pub fn wgsl(&self) -> String {
        let mut s = format!(
            "// Generated from src/wavefront/films.rs: the film in {} buffers of {} pixels, the \
             AOV film in {} of {}.\nconst FILM_BUFFER_PIXELS: u32 = {}u;\nconst \
             AOV_BUFFER_PIXELS: u32 = {}u;\n",
            self.film.buffers(),
            self.film.buffer_pixels,
            self.aov.buffers(),
            self.aov.buffer_pixels,
            self.film.buffer_pixels,
            self.aov.buffer_pixels,
        );
        let film = Access {
            names: &FILM_NAMES[..self.film.buffers()],
            pixel_words: "FILM_PIXEL_WORDS",
            buffer_pixels: "FILM_BUFFER_PIXELS",
        };
        let aov = Access {
            names: &AOV_NAMES[..self.aov.buffers()],
            pixel_words: "AOV_PIXEL_WORDS",
            buffer_pixels: "AOV_BUFFER_PIXELS",
        };
        s += &film.function("film_atomic_add", ", x: u32", "u32", |b| {
            format!("r = atomicAdd(&{b}[w], x);")
        });
        s += &film.function("film_atomic_load", "", "u32", |b| {
            format!("r = atomicLoad(&{b}[w]);")
        });
        // The old value, and 1 where it was exchanged.
        s += &film.function(
            "film_compare_exchange",
            ", expected: u32, value: u32",
            "vec2<u32>",
            |b| {
                format!(
                    "let e = atomicCompareExchangeWeak(&{b}[w], expected, value); \
                     r = vec2<u32>(e.old_value, select(0u, 1u, e.exchanged));"
                )
            },
        );
        s += &aov.function("aov_load", "", "u32", |b| format!("r = {b}[w];"));
        s += &aov.store("aov_store");
        s
    }
}

/// How a film's functions reach its buffers.
struct Access<'a> {
    names: &'a [&'static str],
    pixel_words: &'static str,
    buffer_pixels: &'static str,
}

impl Access<'_> {
    /// The lines that set `w`, the word in the pixel's buffer, and `b`, that buffer's index.
    fn index(&self) -> String {
        if self.names.len() == 1 {
            return format!("    let w = {} * pixel + word;\n", self.pixel_words);
        }
        format!(
            "    let b = pixel / {bp};\n    let w = {pw} * (pixel - b * {bp}) + word;\n",
            bp = self.buffer_pixels,
            pw = self.pixel_words
        )
    }

    /// `statement(name)` for the buffer that holds the pixel: a switch over the buffers, or
    /// the one statement where there is one buffer.
    fn select(&self, statement: impl Fn(&str) -> String) -> String {
        if self.names.len() == 1 {
            return format!("    {}\n", statement(self.names[0]));
        }
        let mut s = String::from("    switch b {\n");
        for (i, name) in self.names.iter().enumerate().skip(1) {
            s += &format!("        case {i}u: {{ {} }}\n", statement(name));
        }
        s += &format!(
            "        default: {{ {} }}\n    }}\n",
            statement(self.names[0])
        );
        s
    }

    /// `fn name(pixel: u32, word: u32{params}) -> ty`, returning what `set(buffer)` sets `r`
    /// to.
    fn function(&self, name: &str, params: &str, ty: &str, set: impl Fn(&str) -> String) -> String {
        format!(
            "fn {name}(pixel: u32, word: u32{params}) -> {ty} {{\n{}    var r: {ty};\n{}    \
             return r;\n}}\n",
            self.index(),
            self.select(set)
        )
    }

    /// `fn name(pixel: u32, word: u32, v: u32)`, storing `v`.
    fn store(&self, name: &str) -> String {
        format!(
            "fn {name}(pixel: u32, word: u32, v: u32) {{\n{}{}}}\n",
            self.index(),
            self.select(|b| format!("{b}[w] = v;"))
        )
    }
}
