// The film: per-pixel sums of the samples, 32.32 fixed point in word pairs (FilmSums on the
// host), the same integers whatever the order of the adds.

// true: f32 compare-and-swap splats (--splat float, for measurements); false: fixed point.
override SPLAT_FLOAT: bool = false;

// The film is split by pixel ranges over as many storage buffers as it needs (lavapipe: 128 MiB,
// 5.6 M pixels each; a pixel never straddles two): film_atomic_add, film_atomic_load and
// film_compare_exchange (generated in the prelude, src/wavefront/films.rs) take the pixel and
// the word within it and find its buffer. A film of one buffer compiles without the switch.

// Adds `v` (≥ 0) to word pair `word`, `word + 1` of film pixel `pixel` as 32.32 fixed point.
// Integer addition is exact and order-independent, so the film is bit-identical from run to run
// (f32 atomics were not); the carry makes the two u32 atomics one 64-bit add, so no 64-bit atomics are needed.
// A pixel's sum before the 1/spp scale must stay below 2^32 (radiance × spp); single splats are
// clamped below 2^31 (MAX_SAMPLE_VALUE, the largest f32 under it). Either limit passed is counted
// (SATURATED_COUNTER: the host warns), never silent.
fn splat_add(pixel: u32, word: u32, v: f32) {
    if v > MAX_SAMPLE_VALUE {
        atomicAdd(&counter_totals[SATURATED_COUNTER], 1u);
    }
    let clamped = clamp(v, 0.0, MAX_SAMPLE_VALUE);
    let whole = floor(clamped);
    let hi = u32(whole);
    // (clamped - whole) · 2^32 ≤ 2^32 - 256 in f32, so the conversion cannot overflow.
    let lo = u32((clamped - whole) * SPLAT_FRACTION);
    let old = film_atomic_add(pixel, word, lo);
    var carry = 0u;
    if old + lo < old {
        carry = 1u;
    }
    // Most splats are below 1 and carry nothing: lanes with nothing to add skip their atomic.
    if hi + carry != 0u {
        let old_hi = film_atomic_add(pixel, word + 1u, hi + carry);
        if old_hi + hi + carry < old_hi {
            atomicAdd(&counter_totals[SATURATED_COUNTER], 1u);
        }
    }
}

// The alternative for the measurements (--splat float): f32 sums by compare-and-swap in the
// first three words of the pixel; the order of the adds changes the low bits from run to run.
fn splat_add_float(pixel: u32, word: u32, v: f32) {
    var old = film_atomic_load(pixel, word);
    loop {
        let r = film_compare_exchange(pixel, word, old, bitcast<u32>(bitcast<f32>(old) + v));
        if r.y != 0u {
            break;
        }
        old = r.x;
    }
}

// Adds `value` to `pixel`; false when it was not finite (dropped and counted, as on the CPU).
fn splat(pixel: u32, value: vec3<f32>) -> bool {
    let big = bitcast<f32>(0x7f800000u);
    if !(abs(value.x) < big && abs(value.y) < big && abs(value.z) < big) {
        atomicAdd(&counter_totals[INVALID_COUNTER], 1u);
        return false;
    }
    if SPLAT_FLOAT {
        splat_add_float(pixel, 0u, value.x);
        splat_add_float(pixel, 1u, value.y);
        splat_add_float(pixel, 2u, value.z);
    } else {
        splat_add(pixel, 0u, value.x);
        splat_add(pixel, FILM_CHANNEL_WORDS, value.y);
        splat_add(pixel, 2u * FILM_CHANNEL_WORDS, value.z);
    }
    return true;
}

