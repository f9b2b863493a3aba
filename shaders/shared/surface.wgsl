// Surface interactions and the Lambertian BSDF of src/reference/surface.rs.
#import bvh

struct Interaction {
    position: vec3<f32>,
    // Unit geometric normal on the side the ray came from.
    ng: vec3<f32>,
    // Unit shading normal, in the same hemisphere as ng.
    ns: vec3<f32>,
    // Scene triangle index.
    triangle: u32,
    albedo: vec3<f32>,
    // False for a one-sided back face: black, but it blocks the ray.
    scatters: bool,
}

fn wrap_texel(i: i32, n: i32, mode: u32) -> i32 {
    if mode == WRAP_REPEAT {
        return ((i % n) + n) % n;
    }
    if mode == WRAP_CLAMP_TO_EDGE {
        return clamp(i, 0, n - 1);
    }
    let m = ((i % (2 * n)) + 2 * n) % (2 * n);
    if m < n {
        return m;
    }
    return 2 * n - 1 - m;
}

fn texel(tex: Texture, x: i32, y: i32) -> vec3<f32> {
    let xs = wrap_texel(x, i32(tex.width), tex.wrap & ((1u << WRAP_T_SHIFT) - 1u));
    let ys = wrap_texel(y, i32(tex.height), tex.wrap >> WRAP_T_SHIFT);
    return table_vec4(texels, tex.offset + u32(ys) * tex.width + u32(xs)).xyz;
}

// Bilinear lookup, as Texture::sample.
fn sample_texture(index: i32, uv: vec2<f32>) -> vec3<f32> {
    let tex = load_texture(u32(index));
    let x = uv.x * f32(tex.width) - 0.5;
    let y = uv.y * f32(tex.height) - 0.5;
    if !(abs(x) < infinity() && abs(y) < infinity()) {
        return table_vec4(texels, tex.offset).xyz;
    }
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let xi = i32(x0);
    let yi = i32(y0);
    let top = mix(texel(tex, xi, yi), texel(tex, xi + 1, yi), fx);
    let bottom = mix(texel(tex, xi, yi + 1), texel(tex, xi + 1, yi + 1), fx);
    return mix(top, bottom, fy);
}

fn triangle_vertices(tri: u32) -> array<vec3<f32>, 3> {
    let idx = table_row(tri_info, tri);
    return array<vec3<f32>, 3>(
        vertex_position(idx.x).xyz,
        vertex_position(idx.y).xyz,
        vertex_position(idx.z).xyz,
    );
}

// The surface a ray from direction `dir` hit.
fn interaction(hit: Hit, dir: vec3<f32>) -> Interaction {
    let tri = hit.triangle;
    let idx = table_row(tri_info, tri);
    let v0 = load_vertex(idx.x);
    let v1 = load_vertex(idx.y);
    let v2 = load_vertex(idx.z);
    let material = load_surface_material(idx.w);
    var ng = normalize(cross(v1.position.xyz - v0.position.xyz, v2.position.xyz - v0.position.xyz));
    let b1 = hit.b1;
    let b2 = hit.b2;
    let b0 = 1.0 - b1 - b2;
    let p = b0 * v0.position.xyz + b1 * v1.position.xyz + b2 * v2.position.xyz;
    let n = b0 * v0.normal.xyz + b1 * v1.normal.xyz + b2 * v2.normal.xyz;
    let uv = b0 * vec2<f32>(v0.position.w, v0.normal.w) + b1 * vec2<f32>(v1.position.w, v1.normal.w)
        + b2 * vec2<f32>(v2.position.w, v2.normal.w);
    let color = b0 * v0.color.xyz + b1 * v1.color.xyz + b2 * v2.color.xyz;
    var ns = vec3<f32>(0.0);
    let len2 = dot(n, n);
    if len2 > 0.0 && len2 < infinity() {
        ns = n * inverseSqrt(len2);
    }
    if ns.x == 0.0 && ns.y == 0.0 && ns.z == 0.0 {
        ns = ng;
    }
    if dot(ns, ng) < 0.0 {
        ns = -ns;
    }
    var out: Interaction;
    out.position = p;
    out.triangle = tri;
    out.scatters = true;
    if dot(dir, ng) > 0.0 {
        if material.double_sided == 0u {
            out.scatters = false;
            return out;
        }
        ng = -ng;
        ns = -ns;
    }
    out.ng = ng;
    out.ns = ns;
    var albedo = material.base_color.xyz * color;
    if SCENE_HAS_TEXTURES && material.texture >= 0 {
        albedo *= sample_texture(material.texture, uv);
    }
    // Seen from below its shading horizon the surface reflects nothing (Tracer::intersect).
    if dot(dir, ns) >= 0.0 {
        albedo = vec3<f32>(0.0);
    }
    out.albedo = albedo;
    return out;
}

// Lambertian fs = albedo / π for reflection into the side the ray arrived from, above the
// shading horizon too (Interaction::bsdf).
fn bsdf_eval(x: Interaction, wi: vec3<f32>) -> vec3<f32> {
    if dot(wi, x.ng) > 0.0 && dot(wi, x.ns) > 0.0 {
        return x.albedo * FRAC_1_PI;
    }
    return vec3<f32>(0.0);
}

fn bsdf_pdf(x: Interaction, wi: vec3<f32>) -> f32 {
    if dot(wi, x.ng) > 0.0 {
        return max(dot(wi, x.ns), 0.0) * FRAC_1_PI;
    }
    return 0.0;
}
