// The film: per-pixel sums of the samples, 32.32 fixed point in word pairs (FilmSums on the
// host), the same integers whatever the order of the adds.

// true: f32 compare-and-swap splats (--splat float, for measurements); false: fixed point.
override SPLAT_FLOAT: bool = false;

// The film is one buffer, or two where it is larger than one storage buffer may be (lavapipe:
// 128 MiB, 5.6 M pixels): words from FILM_SPLIT_WORDS on are in splat_film_hi (a word pair and a
// pixel never straddle the split). FILM_SPLIT is a constant, so a film of one buffer compiles
// without the test.
fn film_atomic_add(word: u32, x: u32) -> u32 {
    if FILM_SPLIT && word >= FILM_SPLIT_WORDS {
        return atomicAdd(&splat_film_hi[word - FILM_SPLIT_WORDS], x);
    }
    return atomicAdd(&splat_film[word], x);
}

// Adds `v` (≥ 0) to film word pair `word`, `word + 1` as 32.32 fixed point. Integer addition is
// exact and order-independent, so the film is bit-identical from run to run (f32 atomics were
// not); the carry makes the two u32 atomics one 64-bit add, so no 64-bit atomics are needed.
// A pixel's sum before the 1/spp scale must stay below 2^32 (radiance × spp); single splats are
// clamped below 2^31 (MAX_SAMPLE_VALUE, the largest f32 under it). Either limit passed is counted
// (SATURATED_COUNTER: the host warns), never silent.
fn splat_add(word: u32, v: f32) {
    if v > MAX_SAMPLE_VALUE {
        atomicAdd(&counter_totals[SATURATED_COUNTER], 1u);
    }
    let clamped = clamp(v, 0.0, MAX_SAMPLE_VALUE);
    let whole = floor(clamped);
    let hi = u32(whole);
    // (clamped - whole) · 2^32 ≤ 2^32 - 256 in f32, so the conversion cannot overflow.
    let lo = u32((clamped - whole) * SPLAT_FRACTION);
    let old = film_atomic_add(word, lo);
    var carry = 0u;
    if old + lo < old {
        carry = 1u;
    }
    // Most splats are below 1 and carry nothing: lanes with nothing to add skip their atomic.
    if hi + carry != 0u {
        let old_hi = film_atomic_add(word + 1u, hi + carry);
        if old_hi + hi + carry < old_hi {
            atomicAdd(&counter_totals[SATURATED_COUNTER], 1u);
        }
    }
}

// The alternative for the measurements (--splat float): f32 sums by compare-and-swap in the
// first three words of the pixel; the order of the adds changes the low bits from run to run.
fn splat_add_float(word: u32, v: f32) {
    if FILM_SPLIT && word >= FILM_SPLIT_WORDS {
        let w = word - FILM_SPLIT_WORDS;
        var old = atomicLoad(&splat_film_hi[w]);
        loop {
            let r = atomicCompareExchangeWeak(&splat_film_hi[w], old, bitcast<u32>(bitcast<f32>(old) + v));
            if r.exchanged {
                break;
            }
            old = r.old_value;
        }
        return;
    }
    var old = atomicLoad(&splat_film[word]);
    loop {
        let r = atomicCompareExchangeWeak(&splat_film[word], old, bitcast<u32>(bitcast<f32>(old) + v));
        if r.exchanged {
            break;
        }
        old = r.old_value;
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
        splat_add_float(FILM_PIXEL_WORDS * pixel, value.x);
        splat_add_float(FILM_PIXEL_WORDS * pixel + 1u, value.y);
        splat_add_float(FILM_PIXEL_WORDS * pixel + 2u, value.z);
    } else {
        splat_add(FILM_PIXEL_WORDS * pixel, value.x);
        splat_add(FILM_PIXEL_WORDS * pixel + FILM_CHANNEL_WORDS, value.y);
        splat_add(FILM_PIXEL_WORDS * pixel + 2u * FILM_CHANNEL_WORDS, value.z);
    }
    return true;
}

