// The environment of src/scene/environment.rs: a constant radiance, or an equirectangular map
// with Mitsuba 3's mapping (texels as grid points, bilinear, wrapping in u) sampled by a
// piecewise-constant distribution over its cells. `d` points away from the scene.
#import warp

// Grid coordinates of world direction d: x in column units (wrapping), y in row units.
fn env_grid(d: vec3<f32>) -> vec2<f32> {
    let c = params.env_rotation.x;
    let s = params.env_rotation.y;
    let m = vec3<f32>(c * d.x - s * d.z, d.y, s * d.x + c * d.z);
    var u = atan2(m.x, -m.z) / (2.0 * PI);
    u = u - floor(u);
    let v = acos(clamp(m.y, -1.0, 1.0)) / PI;
    return vec2<f32>(u * f32(params.env_map.x) - 0.5, v * f32(params.env_map.y - 1u));
}

// The cell (column, row) holding grid point g.
fn env_cell(g: vec2<f32>) -> vec2<u32> {
    let w = i32(params.env_map.x);
    let c = ((i32(floor(g.x)) % w) + w) % w;
    let r = min(u32(max(floor(g.y), 0.0)), params.env_map.y - 2u);
    return vec2<u32>(u32(c), r);
}

fn env_texel(row: u32, col: u32) -> vec3<f32> {
    let w = params.env_map.x;
    return table_vec4(environment, row * w + col % w).xyz;
}

fn env_radiance_from(d: vec3<f32>) -> vec3<f32> {
    if !SCENE_HAS_ENVIRONMENT_MAP {
        return params.env_radiance.xyz;
    }
    let g = env_grid(d);
    let cell = env_cell(g);
    let fx = g.x - floor(g.x);
    let fy = clamp(g.y - f32(cell.y), 0.0, 1.0);
    let top = mix(env_texel(cell.y, cell.x), env_texel(cell.y, cell.x + 1u), fx);
    let bottom = mix(env_texel(cell.y + 1u, cell.x), env_texel(cell.y + 1u, cell.x + 1u), fx);
    return mix(top, bottom, fy);
}

fn env_word(i: u32) -> f32 {
    return bitcast<f32>(table_word(environment_cdf, i));
}

fn env_cell_pdf(cell: vec2<u32>) -> f32 {
    return env_word(params.env_map.w + cell.y * params.env_map.x + cell.x);
}

// Density per solid angle of env_sample returning d.
fn env_pdf(d: vec3<f32>) -> f32 {
    if !SCENE_HAS_ENVIRONMENT_MAP {
        return UNIFORM_SPHERE_PDF;
    }
    return env_cell_pdf(env_cell(env_grid(d)));
}

// The bin i of the n-bin cdf at word `first` with cdf[i] <= u < cdf[i + 1]
// (Distribution1D::sample).
fn env_cdf_search(first: u32, n: u32, u: f32) -> u32 {
    var lo = 0u;
    var hi = n + 1u;
    while lo < hi {
        let mid = (lo + hi) / 2u;
        if env_word(first + mid) <= u {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    return clamp(lo, 1u, n) - 1u;
}

// Where u lies in [lo, hi), as a fraction below 1.
fn env_remap(u: f32, lo: f32, hi: f32) -> f32 {
    if hi > lo {
        return clamp((u - lo) / (hi - lo), 0.0, 0.99999994);
    }
    return 0.5;
}

struct EnvSample {
    dir: vec3<f32>,
    pdf: f32,
}

fn env_sample(u: vec2<f32>) -> EnvSample {
    if !SCENE_HAS_ENVIRONMENT_MAP {
        return EnvSample(uniform_sphere(u), UNIFORM_SPHERE_PDF);
    }
    let w = params.env_map.x;
    let h = params.env_map.y;
    let r = env_cdf_search(0u, h - 1u, u.x);
    let first = params.env_map.z + r * (w + 1u);
    let c = env_cdf_search(first, w, u.y);
    let fy = env_remap(u.x, env_word(r), env_word(r + 1u));
    let fx = env_remap(u.y, env_word(first + c), env_word(first + c + 1u));
    let phi = 2.0 * PI * ((f32(c) + 0.5 + fx) / f32(w));
    let cos0 = cos(PI * f32(r) / f32(h - 1u));
    let cos1 = cos(PI * f32(r + 1u) / f32(h - 1u));
    let cos_theta = clamp(cos0 - fy * (cos0 - cos1), -1.0, 1.0);
    let sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
    let m = vec3<f32>(sin_theta * sin(phi), cos_theta, -sin_theta * cos(phi));
    let cr = params.env_rotation.x;
    let sr = params.env_rotation.y;
    let d = vec3<f32>(cr * m.x + sr * m.z, m.y, -sr * m.x + cr * m.z);
    return EnvSample(d, env_cell_pdf(vec2<u32>(c, r)));
}
