// Surface interactions and their BSDF in world space (src/reference/surface.rs).
#import bvh
#import bsdf
#import rng

struct Interaction {
    position: vec3<f32>,
    // Unit geometric normal on the side the ray came from.
    ng: vec3<f32>,
    // Unit shading normal, in the same hemisphere as ng.
    ns: vec3<f32>,
    // Scene triangle index.
    triangle: u32,
    // xy: TEXCOORD_0; zw: TEXCOORD_1 (scene::TexCoords).
    uv: vec4<f32>,
    // The material at the point, in the frame of ns.
    bsdf: Bsdf,
    // False for a one-sided back face: black, but it blocks the ray.
    scatters: bool,
    // Beer-Lambert transmittance of the segment that reached the point (below 1 where it ran
    // inside an absorbing volume: it hit the volume's boundary from behind).
    transmittance: vec3<f32>,
    // The material's index, and whether the ray arrived at the back of the surface (ng, ns are
    // the front ones reversed): where a bdpt connection reads the point's volume.
    material: u32,
    back: bool,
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

// The sRGB transfer function's inverse (as material::SRGB_TO_LINEAR).
fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    return select(pow((c + 0.055) / 1.055, vec3<f32>(2.4)), c / 12.92, c <= vec3<f32>(0.04045));
}

// Texel i of the texel tables: RGBA8 words, four to a row, in layers (gpu::table::LAYER_ROWS)
// of TEXELS_PER_IMAGE a table (layout::TEXEL_IMAGES of them).
fn texel_word(i: u32) -> u32 {
    let image = i / TEXELS_PER_IMAGE;
    let row = (i % TEXELS_PER_IMAGE) / 4u;
    let at = vec2<u32>(row % TABLE_WIDTH, (row / TABLE_WIDTH) % TEXEL_LAYER_HEIGHT);
    let layer = row / (TABLE_WIDTH * TEXEL_LAYER_HEIGHT);
    // TEXEL_IMAGES_USED is a constant: the choice folds away in scenes with fewer images.
    var texel: vec4<u32>;
    if TEXEL_IMAGES_USED <= 1u || image == 0u {
        texel = textureLoad(texels0, at, layer);
    } else if TEXEL_IMAGES_USED <= 2u || image == 1u {
        texel = textureLoad(texels1, at, layer);
    } else if TEXEL_IMAGES_USED <= 3u || image == 2u {
        texel = textureLoad(texels2, at, layer);
    } else {
        texel = textureLoad(texels3, at, layer);
    }
    return texel[i % 4u];
}

// Texel (x, y) of a texture, wrapped and decoded (Texture::texel): linear rgb and alpha.
fn texel(tex: Texture, x: i32, y: i32) -> vec4<f32> {
    let xs = wrap_texel(x, i32(tex.width), tex.flags & 0xffu);
    let ys = wrap_texel(y, i32(tex.height), (tex.flags >> WRAP_T_SHIFT) & 0xffu);
    let c = unpack4x8unorm(texel_word(tex.offset + u32(ys) * tex.width + u32(xs)));
    if (tex.flags & TEXTURE_SRGB) != 0u {
        return vec4<f32>(srgb_to_linear(c.xyz), c.w);
    }
    return c;
}

// A material's texture `index` at a point's texture coordinates (xy: TEXCOORD_0, zw:
// TEXCOORD_1), through its set and transform, bilinear (Scene::texel): linear rgb and alpha.
fn sample_texture(index: i32, uvs: vec4<f32>) -> vec4<f32> {
    let tex = load_texture(u32(index));
    var p = uvs.xy;
    if SCENE_HAS_UV1 && (tex.flags & TEXTURE_UV1) != 0u {
        p = uvs.zw;
    }
    let uv = vec2<f32>(dot(tex.transform_u.xyz, vec3<f32>(p, 1.0)), dot(tex.transform_v.xyz, vec3<f32>(p, 1.0)));
    let x = uv.x * f32(tex.width) - 0.5;
    let y = uv.y * f32(tex.height) - 0.5;
    if !(abs(x) < 1e9 && abs(y) < 1e9) {
        return texel(tex, 0, 0);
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

// scene::normal_mapped: the shading normal of a tangent-space normal texel about n.
fn normal_mapped(n: vec3<f32>, t: vec4<f32>, texel: vec3<f32>, scale: f32) -> vec3<f32> {
    let tp = t.xyz - n * dot(n, t.xyz);
    let tl = dot(tp, tp);
    var m = 2.0 * texel - vec3<f32>(1.0);
    m = vec3<f32>(m.x * scale, m.y * scale, m.z);
    if !(tl > 0.0) || dot(m, m) < 1e-6 {
        return n;
    }
    let tangent = tp * inverseSqrt(tl);
    var sign = 1.0;
    if t.w < 0.0 {
        sign = -1.0;
    }
    let bitangent = cross(n, tangent) * sign;
    let mapped = tangent * m.x + bitangent * m.y + n * m.z;
    let ml = dot(mapped, mapped);
    if !(ml > 0.0 && ml < infinity()) {
        return n;
    }
    return mapped * inverseSqrt(ml);
}

// rng::alpha_coin: the blend's random choice for a ray and a triangle.
fn alpha_coin(tri: u32, origin: vec3<f32>, dir: vec3<f32>) -> f32 {
    let o = bitcast<vec3<u32>>(origin);
    let d = bitcast<vec3<u32>>(dir);
    return f32(pcg4d(vec4<u32>(tri, o.x ^ d.z, o.y ^ d.x, o.z ^ d.y)).x >> 8u) * (1.0 / 16777216.0);
}

// Scene::passes: a ray passes scene triangle `tri` at (b1, b2) where its base colour's alpha
// (factor × texture × COLOR_0) is cut out (MASK) or the coin lets it through (BLEND).
fn alpha_passes(tri: u32, b1: f32, b2: f32, origin: vec3<f32>, dir: vec3<f32>) -> bool {
    let idx = table_row(tri_info, tri);
    let m = load_alpha_material(idx.w);
    let b0 = 1.0 - b1 - b2;
    var alpha = m.alpha;
    if SCENE_HAS_VERTEX_COLORS || (SCENE_HAS_TEXTURES && m.texture >= 0) {
        let v0 = load_vertex(idx.x);
        let v1 = load_vertex(idx.y);
        let v2 = load_vertex(idx.z);
        alpha *= b0 * v0.color.w + b1 * v1.color.w + b2 * v2.color.w;
        if SCENE_HAS_TEXTURES && m.texture >= 0 {
            let uv0 = b0 * vec2<f32>(v0.position.w, v0.normal.w) + b1 * vec2<f32>(v1.position.w, v1.normal.w)
                + b2 * vec2<f32>(v2.position.w, v2.normal.w);
            let uv = vec4<f32>(uv0, b0 * v0.uv1.xy + b1 * v1.uv1.xy + b2 * v2.uv1.xy);
            alpha *= sample_texture(m.texture, uv).w;
        }
    }
    if (m.flags & MATERIAL_ALPHA_MASK) != 0u {
        return alpha < m.alpha_cutoff;
    }
    return alpha_coin(tri, origin, dir) >= alpha;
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
    let uv0 = b0 * vec2<f32>(v0.position.w, v0.normal.w) + b1 * vec2<f32>(v1.position.w, v1.normal.w)
        + b2 * vec2<f32>(v2.position.w, v2.normal.w);
    let uv = vec4<f32>(uv0, b0 * v0.uv1.xy + b1 * v1.uv1.xy + b2 * v2.uv1.xy);
    let color = b0 * v0.color.xyz + b1 * v1.color.xyz + b2 * v2.color.xyz;
    var ns = vec3<f32>(0.0);
    let len2 = dot(n, n);
    if len2 > 0.0 && len2 < infinity() {
        ns = n * inverseSqrt(len2);
        if SCENE_HAS_NORMAL_MAPS && SCENE_HAS_TEXTURES && material.normal_texture >= 0 {
            let t = b0 * v0.tangent + b1 * v1.tangent + b2 * v2.tangent;
            ns = normal_mapped(ns, t, sample_texture(material.normal_texture, uv).xyz, material.normal_scale);
        }
    }
    if ns.x == 0.0 && ns.y == 0.0 && ns.z == 0.0 {
        ns = ng;
    }
    // The coat's normal turns with the shading normal.
    var coat_side = 1.0;
    if dot(ns, ng) < 0.0 {
        ns = -ns;
        coat_side = -1.0;
    }
    var out: Interaction;
    out.position = p;
    out.triangle = tri;
    out.uv = uv;
    out.scatters = true;
    out.transmittance = vec3<f32>(1.0);
    out.material = idx.w;
    let front = dot(dir, ng) <= 0.0;
    out.back = !front;
    if SCENE_HAS_VOLUMES && !front {
        out.transmittance = beer_lambert(material.absorption.xyz, hit.t * length(dir));
    }
    if !front {
        if (material.flags & MATERIAL_TWO_SIDED) == 0u {
            out.scatters = false;
            return out;
        }
        ng = -ng;
        ns = -ns;
        coat_side = -coat_side;
    }
    out.ng = ng;
    out.ns = ns;
    var base = material.base_color.xyz * color;
    if SCENE_HAS_TEXTURES && material.texture >= 0 {
        base *= sample_texture(material.texture, uv).xyz;
    }
    out.bsdf = lambertian_bsdf(base);
    if SCENE_HAS_GLOSSY && (material.flags & MATERIAL_LAMBERTIAN) == 0u {
        // Material::bsdf
        var mr = vec3<f32>(1.0);
        if SCENE_HAS_TEXTURES && material.metallic_roughness_texture >= 0 {
            mr = sample_texture(material.metallic_roughness_texture, uv).xyz;
        }
        var transmission = material.transmission;
        if SCENE_HAS_TRANSMISSION && SCENE_HAS_TEXTURES && material.transmission_texture >= 0 {
            transmission = clamp(transmission * sample_texture(material.transmission_texture, uv).x, 0.0, 1.0);
        }
        let roughness = clamp(material.roughness * mr.y, 0.0, 1.0);
        var alpha = 0.0;
        if roughness > 0.0 {
            alpha = max(roughness * roughness, MIN_ALPHA);
        }
        var eta = material.ior;
        if !front {
            eta = 1.0 / eta;
        }
        out.bsdf = base_bsdf(base, clamp(material.base_color.w * mr.z, 0.0, 1.0), alpha, transmission, eta, material.flags & MATERIAL_THIN);
    }
    out.bsdf = with_extensions(out.bsdf, material, uv);
    // The coat's own normal texture, about the interpolated normal (Scene::interpolate).
    let coat_texture = material.layer_textures_3.y;
    if SCENE_HAS_EXTENSIONS && SCENE_HAS_NORMAL_MAPS && SCENE_HAS_TEXTURES && coat_texture >= 0 && len2 > 0.0 && len2 < infinity() {
        let t = b0 * v0.tangent + b1 * v1.tangent + b2 * v2.tangent;
        let c = normal_mapped(n * inverseSqrt(len2), t, sample_texture(coat_texture, uv).xyz, material.layer_factors_2.z);
        out.bsdf.coat_normal = coat_in_frame(ns, c * coat_side);
    }
    return out;
}

// reference::coat_in_frame: the coat's unit normal in the frame of ns; +z where it is
// degenerate or not above the shading horizon.
fn coat_in_frame(ns: vec3<f32>, coat: vec3<f32>) -> vec3<f32> {
    let c = coat * frame_of(ns);
    let len2 = dot(c, c);
    if len2 > 0.0 && len2 < infinity() {
        let unit = c * inverseSqrt(len2);
        if unit.z > 1e-4 {
            return unit;
        }
    }
    return vec3<f32>(0.0, 0.0, 1.0);
}

fn texel_or_white(index: i32, uv: vec4<f32>) -> vec4<f32> {
    if SCENE_HAS_TEXTURES && index >= 0 {
        return sample_texture(index, uv);
    }
    return vec4<f32>(1.0);
}

// Scene::bsdf's extensions (scene::Extensions::specular_fresnel and layers): the dielectric's
// Fresnel and the layers at texture coordinates uv.
fn with_extensions(b_in: Bsdf, material: Material, uv: vec4<f32>) -> Bsdf {
#if !SCENE_HAS_EXTENSIONS
    return b_in;
#else
    var b = b_in;
    if (material.flags & MATERIAL_EXTENDED) == 0u {
        return b;
    }
    let t = material.layer_textures;
    if !bsdf_is_lambertian(b) {
        let factor = clamp(material.specular.w * texel_or_white(t.x, uv).w, 0.0, 1.0);
        b.specular_f0 = min(material.specular.xyz * texel_or_white(t.y, uv).xyz, vec3<f32>(1.0)) * factor;
        b.specular_f90 = factor;
    }
    let f = material.layer_factors;
    b.coat = clamp(f.x * texel_or_white(t.z, uv).x, 0.0, 1.0);
    let coat_roughness = clamp(f.y * texel_or_white(t.w, uv).y, 0.0, 1.0);
    b.coat_alpha = 0.0;
    if coat_roughness > 0.0 {
        b.coat_alpha = max(coat_roughness * coat_roughness, MIN_ALPHA);
    }
    let t2 = material.layer_textures_2;
    b.sheen_color = clamp(material.sheen.xyz * texel_or_white(t2.x, uv).xyz, vec3<f32>(0.0), vec3<f32>(1.0));
    b.sheen_roughness = clamp(f.z * texel_or_white(t2.y, uv).w, SHEEN_MIN_ROUGHNESS, 1.0);
    b.iridescence = clamp(f.w * texel_or_white(t2.z, uv).x, 0.0, 1.0);
    b.iridescence_ior = material.sheen.w;
    var thickness = material.layer_factors_2.y;
    if t2.w >= 0 {
        thickness = mix(material.layer_factors_2.x, material.layer_factors_2.y, texel_or_white(t2.w, uv).y);
    }
    b.iridescence_thickness = max(thickness, 0.0);
    b.sheen_table = material.layer_textures_3.x;
    return b;
#endif
}

// reference::radiance_reference: the roulette reference of a radiance path after it sampled wi
// at x (a refraction divides it by η'²).
fn radiance_reference(reference: f32, x: Interaction, wi: vec3<f32>) -> f32 {
    if SCENE_HAS_TRANSMISSION && dot(wi, x.ng) < 0.0 && (x.bsdf.flags & MATERIAL_THIN) == 0u {
        return reference / (x.bsdf.eta * x.bsdf.eta);
    }
    return reference;
}

// exp(-σ d) per channel; 1 where σ is 0, whatever d.
fn beer_lambert(sigma: vec3<f32>, distance: f32) -> vec3<f32> {
    return select(vec3<f32>(1.0), exp(-sigma * distance), sigma > vec3<f32>(0.0));
}

// Whether w lies on the same side of both normals (Interaction::agrees): directions between the
// shading and geometric horizons get no scattering.
fn agrees(x: Interaction, w: vec3<f32>) -> bool {
    let g = dot(w, x.ng);
    let s = dot(w, x.ns);
    return (g > 0.0 && s > 0.0) || (g < 0.0 && s < 0.0);
}

fn frame_to_local(n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    return v * frame_of(n);
}

// Interaction::scatters: wo on the arrival side unless the surface transmits.
fn scatters(x: Interaction, wo: vec3<f32>, wi: vec3<f32>) -> bool {
    return agrees(x, wo) && agrees(x, wi) && (dot(wo, x.ng) > 0.0 || bsdf_transmits(x.bsdf));
}

// fs(wo, wi) without its delta lobes (Interaction::bsdf); `importance`: the adjoint.
fn bsdf_eval(x: Interaction, wo: vec3<f32>, wi: vec3<f32>, importance: bool) -> vec3<f32> {
    if bsdf_is_pure_lambertian(x.bsdf) {
        // The general test below, cheaper: a Lambertian reflects, so both directions must lie
        // above both normals.
        if dot(wo, x.ng) > 0.0 && dot(wo, x.ns) > 0.0 && dot(wi, x.ng) > 0.0 && dot(wi, x.ns) > 0.0 {
            return x.bsdf.base_color * FRAC_1_PI;
        }
        return vec3<f32>(0.0);
    }
    if !scatters(x, wo, wi) {
        return vec3<f32>(0.0);
    }
    return bsdf_local_eval(x.bsdf, frame_to_local(x.ns, wo), frame_to_local(x.ns, wi), importance);
}

// Solid-angle density of bsdf_sample drawing wi from wo (Interaction::bsdf_pdf).
fn bsdf_pdf(x: Interaction, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    if bsdf_is_pure_lambertian(x.bsdf) {
        if dot(wo, x.ng) > 0.0 && dot(wo, x.ns) > 0.0 && dot(wi, x.ng) > 0.0 && dot(wi, x.ns) > 0.0 {
            return dot(wi, x.ns) * FRAC_1_PI;
        }
        return 0.0;
    }
    if !scatters(x, wo, wi) {
        return 0.0;
    }
    return bsdf_local_pdf(x.bsdf, frame_to_local(x.ns, wo), frame_to_local(x.ns, wi));
}

// Interaction::sample_bsdf: weight = fs · |wi·ns| / p, with the adjoint shading-normal
// correction |wo·ns| |wi·ng| / (|wo·ng| |wi·ns|) in importance mode.
fn bsdf_sample(x: Interaction, wo: vec3<f32>, u: vec3<f32>, importance: bool) -> BsdfSample {
    if dot(wo, x.ng) <= 0.0 || !agrees(x, wo) {
        return no_bsdf_sample();
    }
    if bsdf_is_pure_lambertian(x.bsdf) {
        // Cosine about ns and above ng too: the general path below, without its frames.
        let wi = frame_to_world(x.ns, cosine_hemisphere(u.xy));
        let cos_s = dot(wi, x.ns);
        if dot(wi, x.ng) <= 0.0 || cos_s <= 0.0 {
            return no_bsdf_sample();
        }
        var weight = x.bsdf.base_color;
        if importance {
            weight *= abs(dot(wo, x.ns)) * abs(dot(wi, x.ng)) / (abs(dot(wo, x.ng)) * cos_s);
        }
        return BsdfSample(wi, weight, cos_s * FRAC_1_PI, false, true);
    }
    var s = bsdf_local_sample(x.bsdf, frame_to_local(x.ns, wo), u, importance);
    s.wi = frame_to_world(x.ns, s.wi);
    if !s.valid || !agrees(x, s.wi) {
        return no_bsdf_sample();
    }
    if importance {
        s.weight *= abs(dot(wo, x.ns)) * abs(dot(s.wi, x.ng)) / (abs(dot(wo, x.ng)) * abs(dot(s.wi, x.ns)));
    }
    return s;
}

// Off the surface on w's side (Interaction::offset_towards).
fn offset_towards(x: Interaction, w: vec3<f32>) -> vec3<f32> {
    if dot(w, x.ng) >= 0.0 {
        return offset_ray_origin(x.position, x.ng);
    }
    return offset_ray_origin(x.position, -x.ng);
}
