//! Per-pixel sums of samples in 32.32 fixed point: what both backends accumulate, so that sums
//! over any split of the samples add up to the same integers (integer addition is exact and
//! order-free) and the image made from them is the same bit for bit.

use super::Film;
use glam::Vec3;
use std::sync::atomic::{AtomicU64, Ordering};

/// Units of one sample value per 1.0: the low 32 bits of a sum are its fraction.
pub const FIXED_ONE: f64 = 4294967296.0;
/// The largest value one sample adds (the largest f32 below 2^31); larger ones are clamped, as
/// the GPU's `splat_add` does. A pixel's sum wraps past 2^32 (radiance × samples).
pub const MAX_SAMPLE_VALUE: f32 = 2147483520.0;

/// One sample value as fixed point: floor(v · 2^32) of v clamped to [0, MAX_SAMPLE_VALUE], the
/// same integer as the GPU's (its fraction, taken in f32, is exact).
pub fn fixed(v: f32) -> u64 {
    let v = if v.is_nan() {
        0.0
    } else {
        v.clamp(0.0, MAX_SAMPLE_VALUE)
    };
    // v · 2^32 is exact in f64 and not negative, so the conversion's truncation is the floor
    // (f64::floor is a library call on baseline x86-64, 9% of light tracing).
    (v as f64 * FIXED_ONE) as u64
}

/// Whether a value or an add passed the fixed-point range: a value over MAX_SAMPLE_VALUE
/// (clamped), or a sum past 2^32 (wrapped). Counted and reported, never silent.
fn saturates(x: f32, old: u64, add: u64) -> u32 {
    (x > MAX_SAMPLE_VALUE) as u32 + old.checked_add(add).is_none() as u32
}

/// Adds one sample's value to one pixel's sums; returns how many channels saturated.
pub fn add_sample(sum: &mut [u64; 3], v: Vec3) -> u32 {
    let mut saturated = 0;
    for (s, x) in sum.iter_mut().zip([v.x, v.y, v.z]) {
        let f = fixed(x);
        saturated += saturates(x, *s, f);
        *s = s.wrapping_add(f);
    }
    saturated
}

/// A signed value as fixed point, two's complement (the AOVs: normals are negative too).
pub fn fixed_signed(v: f32) -> u64 {
    let v = if v.is_nan() {
        0.0
    } else {
        v.clamp(-MAX_SAMPLE_VALUE, MAX_SAMPLE_VALUE)
    };
    let x = v as f64 * FIXED_ONE;
    let t = x as i64;
    // Truncation rounds negative values up: floor is one less where it did.
    (if (t as f64) > x { t - 1 } else { t }) as u64
}

/// N sums per pixel, row-major, row 0 at the top; each a u64 of 32.32 fixed point that wraps
/// (as the GPU's word pairs do).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Sums<const N: usize> {
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// width × height entries of N sums each, row-major, row 0 at the top.
    pub sums: Vec<[u64; N]>,
}

/// The image's sums: R, G, B.
pub type FilmSums = Sums<3>;

impl<const N: usize> Sums<N> {
    /// All-zero sums for `width` × `height` pixels.
    pub fn new(width: u32, height: u32) -> Self {
        Sums {
            width,
            height,
            sums: vec![[0; N]; width as usize * height as usize],
        }
    }

    /// Adds `other`'s sums (same size); returns how many wrapped (past 2^32 for the image's
    /// unsigned sums: the caller decides whether that counts).
    pub fn add(&mut self, other: &Self) -> u64 {
        let mut wrapped = 0;
        for (a, b) in self.sums.iter_mut().zip(&other.sums) {
            for c in 0..N {
                let (sum, over) = a[c].overflowing_add(b[c]);
                a[c] = sum;
                wrapped += over as u64;
            }
        }
        wrapped
    }

    /// The mean of each signed sum over its pixel's count in `counts`, as f32 (an adaptive
    /// render's AOVs; 0 where a pixel has no sample).
    pub fn signed_means_per_pixel(&self, counts: &[u32]) -> Vec<[f32; N]> {
        self.sums
            .iter()
            .zip(counts)
            .map(|(s, &n)| {
                let scale = if n == 0 {
                    0.0
                } else {
                    1.0 / (FIXED_ONE * n as f64)
                };
                s.map(|v| (v as i64 as f64 * scale) as f32)
            })
            .collect()
    }

    /// The mean of each signed sum over `samples`, as f32 (the AOVs).
    pub fn signed_means(&self, samples: u64) -> Vec<[f32; N]> {
        let scale = 1.0 / (FIXED_ONE * samples.max(1) as f64);
        self.sums
            .iter()
            .map(|s| s.map(|v| (v as i64 as f64 * scale) as f32))
            .collect()
    }
}

impl FilmSums {
    /// Adds one sample's value to a pixel; returns how many channels saturated.
    pub fn add_sample(&mut self, pixel: usize, v: Vec3) -> u32 {
        add_sample(&mut self.sums[pixel], v)
    }

    /// The image of `samples` samples per pixel: each sum × 1 / (2^32 · samples), in f64, then
    /// rounded to f32. A function of the sums alone, so equal sums give equal images.
    pub fn to_film(&self, samples: u64) -> Film {
        let scale = 1.0 / (FIXED_ONE * samples.max(1) as f64);
        Film {
            width: self.width,
            height: self.height,
            pixels: self
                .sums
                .iter()
                .map(|s| {
                    Vec3::new(
                        (s[0] as f64 * scale) as f32,
                        (s[1] as f64 * scale) as f32,
                        (s[2] as f64 * scale) as f32,
                    )
                })
                .collect(),
        }
    }
}

/// Sums that threads add samples to at once (light paths and bdpt's t = 1 strategies land on any
/// pixel): one film whatever the number of threads, and the same integers whatever their order.
pub struct AtomicSums {
    width: u32,
    height: u32,
    /// As `FilmSums`' layout, so that `into_sums` reuses the allocation.
    sums: Vec<[AtomicU64; 3]>,
}

impl AtomicSums {
    /// All-zero sums for `width` × `height` pixels.
    pub fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        AtomicSums {
            width,
            height,
            sums: (0..n).map(|_| Default::default()).collect(),
        }
    }

    /// Adds one sample's value to a pixel; returns how many channels saturated.
    pub fn add_sample(&self, pixel: usize, v: Vec3) -> u32 {
        let mut saturated = 0;
        for (c, x) in [v.x, v.y, v.z].into_iter().enumerate() {
            let f = fixed(x);
            if f != 0 {
                // fetch_add wraps, as the GPU's word pairs do.
                let old = self.sums[pixel][c].fetch_add(f, Ordering::Relaxed);
                saturated += saturates(x, old, f);
            }
        }
        saturated
    }

    /// The sums added so far, as plain `FilmSums` (the allocation reused).
    pub fn into_sums(self) -> FilmSums {
        FilmSums {
            width: self.width,
            height: self.height,
            // Same size and alignment: collected in place.
            sums: self
                .sums
                .into_iter()
                .map(|s| s.map(AtomicU64::into_inner))
                .collect(),
        }
    }
}

/// Bytes of per-thread films a render may hold; past that its threads share one film of atomics.
pub const PER_THREAD_FILMS_BUDGET: u64 = 512 << 20;

/// The film that threads splat into at once. Integer sums are the same whatever adds them in
/// whatever order, so this is a choice of speed against memory only: a film per worker thread
/// (plain adds) where they fit in PER_THREAD_FILMS_BUDGET, else one shared film of atomics
/// (18% slower light tracing on the Cornell box, one film whatever the number of threads).
pub enum SplatFilm {
    /// One film per worker thread, added together at the end.
    PerThread(Vec<std::sync::Mutex<FilmSums>>),
    /// One film of atomics that every thread adds to.
    Shared(AtomicSums),
}

/// Splats in flight per thread: each add waits this many adds after its cache line is
/// prefetched, so that a splat into a film far larger than the caches costs about what one
/// into a small film does (a light path splats anywhere; BENCHMARKS.md, "Cost against
/// resolution").
const SPLATS_IN_FLIGHT: usize = 8;

/// One thread's way into a `SplatFilm`, held for a chunk of samples. Its adds land when the ring
/// of splats in flight moves on, and the rest at `finish` (or drop); integer sums are the same
/// in any order.
pub struct Splats<'a> {
    film: SplatsInto<'a>,
    in_flight: [(usize, Vec3); SPLATS_IN_FLIGHT],
    /// Entries of `in_flight` that hold a splat, and where the next one goes.
    filled: usize,
    next: usize,
    saturated: u64,
}

enum SplatsInto<'a> {
    Own(std::sync::MutexGuard<'a, FilmSums>),
    Shared(&'a AtomicSums),
}

impl SplatsInto<'_> {
    fn add(&mut self, pixel: usize, v: Vec3) -> u32 {
        match self {
            SplatsInto::Own(film) => film.add_sample(pixel, v),
            SplatsInto::Shared(film) => film.add_sample(pixel, v),
        }
    }

    /// Asks for a pixel's cache lines (its 24 bytes may straddle two).
    fn prefetch(&self, pixel: usize) {
        let first: *const u8 = match self {
            SplatsInto::Own(film) => film.sums[pixel].as_ptr().cast(),
            SplatsInto::Shared(film) => film.sums[pixel].as_ptr().cast(),
        };
        prefetch(first);
        prefetch(first.wrapping_add(23));
    }
}

/// A hint that `p` will be read soon (x86-64's PREFETCHT0; nothing elsewhere).
#[inline(always)]
fn prefetch(p: *const u8) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch never faults, whatever the address.
    #[allow(unused_unsafe)]
    unsafe {
        std::arch::x86_64::_mm_prefetch(p.cast(), std::arch::x86_64::_MM_HINT_T0)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

impl Splats<'_> {
    fn new(film: SplatsInto<'_>) -> Splats<'_> {
        Splats {
            film,
            in_flight: [(0, Vec3::ZERO); SPLATS_IN_FLIGHT],
            filled: 0,
            next: 0,
            saturated: 0,
        }
    }

    /// Adds one sample's value to a pixel (saturated adds are counted for `finish`).
    pub fn add_sample(&mut self, pixel: usize, v: Vec3) {
        self.film.prefetch(pixel);
        let (p, old) = self.in_flight[self.next];
        if self.filled == SPLATS_IN_FLIGHT {
            self.saturated += self.film.add(p, old) as u64;
        } else {
            self.filled += 1;
        }
        self.in_flight[self.next] = (pixel, v);
        self.next = (self.next + 1) % SPLATS_IN_FLIGHT;
    }

    fn flush(&mut self) {
        for i in 0..self.filled {
            let (p, v) = self.in_flight[i];
            self.saturated += self.film.add(p, v) as u64;
        }
        self.filled = 0;
        self.next = 0;
    }

    /// Lands the splats in flight; returns how many adds saturated a channel.
    pub fn finish(mut self) -> u64 {
        self.flush();
        self.saturated
    }
}

impl Drop for Splats<'_> {
    fn drop(&mut self) {
        self.flush();
    }
}

impl SplatFilm {
    /// A film for `threads` worker threads: one film each where they fit in
    /// `PER_THREAD_FILMS_BUDGET`, else one shared film of atomics.
    pub fn new(width: u32, height: u32, threads: usize) -> SplatFilm {
        let bytes = width as u64 * height as u64 * 24 * threads as u64;
        if bytes <= PER_THREAD_FILMS_BUDGET {
            SplatFilm::PerThread(
                (0..threads.max(1))
                    .map(|_| std::sync::Mutex::new(FilmSums::new(width, height)))
                    .collect(),
            )
        } else {
            SplatFilm::Shared(AtomicSums::new(width, height))
        }
    }

    /// The calling worker thread's film (rayon's thread index picks it; each is only ever
    /// locked by its own thread, so the lock is never contended).
    pub fn lock(&self) -> Splats<'_> {
        match self {
            SplatFilm::PerThread(films) => {
                let i = rayon::current_thread_index().unwrap_or(0) % films.len();
                Splats::new(SplatsInto::Own(
                    films[i].lock().unwrap_or_else(|e| e.into_inner()),
                ))
            }
            SplatFilm::Shared(film) => Splats::new(SplatsInto::Shared(film)),
        }
    }

    /// Every thread's splats, added into one `FilmSums` (wrapped adds while adding the
    /// per-thread films are not counted).
    pub fn into_sums(self) -> FilmSums {
        match self {
            SplatFilm::PerThread(films) => {
                let mut films = films
                    .into_iter()
                    .map(|f| f.into_inner().unwrap_or_else(|e| e.into_inner()));
                let mut total = films.next().unwrap_or_else(|| FilmSums::new(0, 0));
                for f in films {
                    total.add(&f);
                }
                total
            }
            SplatFilm::Shared(film) => film.into_sums(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_point_is_the_gpus_integer() {
        // floor(v · 2^32), as splat_add's whole part and fraction make it.
        for v in [0.0f32, 1e-9, 0.3, 1.0, 1.5, 17.25, 123456.79, 2.0e9] {
            let whole = v.floor();
            let lo = ((v - whole) * FIXED_ONE as f32) as u32;
            assert_eq!(fixed(v), (whole as u64) << 32 | lo as u64, "{v}");
        }
        assert_eq!(fixed(-1.0), 0);
        for v in [-0.3f32, -1.0, -2.5, 0.3, -1e-9, -7.75] {
            let floor = (v as f64 * FIXED_ONE).floor() as i64;
            assert_eq!(fixed_signed(v) as i64, floor, "{v}");
        }
        assert_eq!(fixed(f32::NAN), 0);
        assert_eq!(fixed(f32::INFINITY), fixed(MAX_SAMPLE_VALUE));
        // Past the range: counted.
        let mut s = [0u64; 3];
        assert_eq!(
            add_sample(&mut s, Vec3::new(3e9, 1.0, 0.0)),
            1,
            "a value over 2^31"
        );
        let mut s = [u64::MAX - 5, 0, 0];
        assert_eq!(
            add_sample(&mut s, Vec3::new(1.0, 1.0, 0.0)),
            1,
            "a sum past 2^32"
        );
        let a = AtomicSums::new(1, 1);
        a.add_sample(0, Vec3::splat(2.0e9));
        assert_eq!(a.add_sample(0, Vec3::splat(2.0e9)), 0);
        assert_eq!(
            a.add_sample(0, Vec3::splat(2.0e9)),
            3,
            "three channels wrap"
        );
    }

    #[test]
    fn sums_of_a_split_equal_the_whole() {
        let values: Vec<Vec3> = (0..1000)
            .map(|i| Vec3::new(i as f32 * 0.37, (i % 7) as f32 * 1e-6, 1e4 / (i + 1) as f32))
            .collect();
        let mut whole = FilmSums::new(1, 1);
        let (mut a, mut b) = (FilmSums::new(1, 1), FilmSums::new(1, 1));
        for (i, v) in values.iter().enumerate() {
            whole.add_sample(0, *v);
            if i % 3 == 0 { &mut a } else { &mut b }.add_sample(0, *v);
        }
        b.add(&a);
        assert_eq!(whole, b);
        let atomic = AtomicSums::new(1, 1);
        for v in values.iter().rev() {
            atomic.add_sample(0, *v);
        }
        assert_eq!(atomic.into_sums(), whole);
    }

    #[test]
    fn per_thread_and_shared_films_hold_the_same_sums() {
        use rayon::prelude::*;
        let splat = |film: &SplatFilm| {
            (0..20_000u32).into_par_iter().for_each(|i| {
                let v = Vec3::new(i as f32 * 1e-3, 1.0 / (i + 1) as f32, (i % 13) as f32);
                film.lock().add_sample((i * 7919 % 64) as usize, v);
            })
        };
        let own = SplatFilm::new(8, 8, rayon::current_num_threads());
        assert!(matches!(own, SplatFilm::PerThread(_)));
        let shared = SplatFilm::Shared(AtomicSums::new(8, 8));
        splat(&own);
        splat(&shared);
        assert_eq!(own.into_sums(), shared.into_sums());
    }
}
