// aov: for every slot of the tile (its pixel and sample: tile.wgsl), the camera ray's first hit: albedo (the
// base colour), shading normal and distance (zeros for a miss), as src/aov.rs computes them;
// added to the pixel's 7 signed 32.32 fixed-point sums (word pairs, lo then hi). One thread
// owns a pixel in a dispatch, so the adds need no atomics.
#import path
#import tile

override WORKGROUP_SIZE: u32 = 64u;

// Adds `v` to word pair `word`, `word + 1` of AOV pixel `pixel` (aov_load and aov_store,
// generated in the prelude, find the pixel's buffer: src/wavefront/films.rs).
fn aov_add(pixel: u32, word: u32, v: f32) {
    let clamped = clamp(v, -MAX_SAMPLE_VALUE, MAX_SAMPLE_VALUE);
    let whole = floor(clamped);
    // Two's complement: floor(v) in the high word, the fraction (exact in f32) in the low.
    let hi = bitcast<u32>(i32(whole));
    let lo = u32((clamped - whole) * SPLAT_FRACTION);
    let old = aov_load(pixel, word);
    aov_store(pixel, word, old + lo);
    var carry = 0u;
    if old + lo < old {
        carry = 1u;
    }
    aov_store(pixel, word + 1u, aov_load(pixel, word + 1u) + hi + carry);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn aov(@builtin(global_invocation_id) id: vec3<u32>) {
    let slot = id.x;
    if slot >= push.count {
        return;
    }
    let pixel = tile_pixel(slot);
    let st = camera_path_start(pixel, tile_sample(slot));
    let h = closest_hit(load_root(), st.origin, st.dir, infinity());
    var v = array<f32, 7>(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    if h.triangle != MISS {
        let x = interaction(h, st.dir);
        var n = x.ns;
        var albedo = vec3<f32>(0.0);
        if x.scatters {
            albedo = x.bsdf.base_color;
        } else {
            // A one-sided back face: black, its normal facing the camera.
            let p = triangle_vertices(h.triangle);
            n = normalize(cross(p[1] - p[0], p[2] - p[0]));
            if dot(n, st.dir) > 0.0 {
                n = -n;
            }
        }
        let depth = length(x.position - st.origin);
        v = array<f32, AOV_CHANNELS>(albedo.x, albedo.y, albedo.z, n.x, n.y, n.z, depth);
    }
    for (var c = 0u; c < AOV_CHANNELS; c++) {
        aov_add(pixel, 2u * c, v[c]);
    }
}
