// Bidirectional path tracing (src/reference/bdpt.rs): subpath vertices in `bdpt_vertices`, their
// densities, the MIS weight of a strategy by the ratio sweep (its far part kept per vertex in
// `bdpt_mis`), and the evaluation of one strategy.
#import sampler
#import warp
#import bvh
#import surface
#import emitter
#import camera

// Vertex kinds are the prelude's KIND_* (reference::bdpt::Kind::code): KIND_EMITTER is y0 on
// an area emitter (normal: the triangle's front); KIND_ENVIRONMENT and KIND_DIRECTIONAL lie at
// infinity (position: the unit direction towards them); KIND_POINT is y0 at a point or spot
// light (base.w: its index in `lights`), a delta in position.

// Row `r` (BDPT_VERTEX_*) of vertex i alone: on lavapipe every row read is a fetch.
fn bdpt_vertex_row(i: u32, r: u32) -> vec4<f32> {
    return bitcast<vec4<f32>>(bdpt_row(BDPT_VERTEX_ROWS * i + r));
}

fn store_bdpt_vertex_row(i: u32, r: u32, value: vec4<f32>) {
    store_bdpt_row(BDPT_VERTEX_ROWS * i + r, bitcast<vec4<u32>>(value));
}

// Whether the subpath left vertex i along a delta lobe (vdelta, one row read).
fn vdelta_at(i: u32) -> bool {
    return (bitcast<u32>(bdpt_vertex_row(i, BDPT_VERTEX_BETA).w) & VERTEX_DELTA) != 0u;
}

// The strategy queues of paths of k segments, one per kind (shared/strategy.wgsl), each with
// two ends (shared/queue.wgsl): counter `strategy_counter` and its tail; entries from
// `strategy_queue_base` on, `strategy_queue_capacity` of them (push.count, the tile's paths,
// for kinds 0-2, of which a path has one each at most; the rest of the buffer, (max_depth - 2)
// × push.count, for kind 3's up to k - 2 per path).
fn strategy_counter(k: u32, kind: u32) -> u32 {
    return STRATEGY_COUNTERS + STRATEGY_KINDS * (k - 1u) + kind;
}

fn strategy_queue_base(kind: u32) -> u32 {
    return min(kind, STRATEGY_KINDS - 1u) * push.count;
}

fn strategy_queue_capacity(kind: u32) -> u32 {
    return select(push.count, (max(params.max_depth, 3u) - 2u) * push.count, kind == STRATEGY_ST);
}

// Vertex i of subpath `side` (0 camera, 1 light) of tile slot `slot`. Vertex i of neighbouring
// slots are neighbours, so the threads of a workgroup, which read the same vertex of consecutive
// paths, read consecutive memory.
fn vertex_index(side: u32, slot: u32, i: u32) -> u32 {
    return (side * (params.max_depth + 1u) + i) * params.paths_in_flight + slot;
}

fn make_vertex(kind: u32, position: vec3<f32>, ng: vec3<f32>, ns: vec3<f32>, b: Bsdf, uv: vec4<f32>, emitter: u32, beta: vec3<f32>, pdf_fwd: f32) -> BdptVertex {
    return BdptVertex(
        vec4<f32>(position, bitcast<f32>(kind)),
        vec4<f32>(ng, pdf_fwd),
        vec4<f32>(ns, 0.0),
        vec4<f32>(beta, bitcast<f32>(b.flags)),
        vec4<f32>(b.base_color, bitcast<f32>(emitter)),
        vec4<f32>(b.metallic, b.alpha, b.transmission, b.eta),
        uv,
    );
}

// A vertex with no surface (the camera, an emitter point, the environment).
fn point_vertex(kind: u32, position: vec3<f32>, normal: vec3<f32>, uv: vec4<f32>, emitter: u32, beta: vec3<f32>, pdf_fwd: f32) -> BdptVertex {
    return make_vertex(kind, position, normal, normal, lambertian_bsdf(vec3<f32>(0.0)), uv, emitter, beta, pdf_fwd);
}

fn surface_vertex(x: Interaction, beta: vec3<f32>) -> BdptVertex {
    var v = make_vertex(KIND_SURFACE, x.position, x.ng, x.ns, x.bsdf, x.uv, emitter_of(x.triangle), beta, 0.0);
    // The material: a connection reads its volume, and its extensions (vinteraction).
    if SCENE_HAS_VOLUMES || SCENE_HAS_EXTENSIONS {
        v.beta.w = bitcast<f32>(x.bsdf.flags | (x.material << VERTEX_MATERIAL_SHIFT) | select(0u, VERTEX_BACK, x.back));
    }
    // The coat's own normal, which needs the tangent frame the vertex does not keep: its x
    // and y in the shading frame (z > 0 follows), 16 bits each.
    if SCENE_HAS_EXTENSIONS && SCENE_HAS_NORMAL_MAPS {
        v.ns.w = bitcast<f32>(pack2x16snorm(x.bsdf.coat_normal.xy));
    }
    return v;
}

// The subpath left v along a delta lobe.
fn vdelta(v: BdptVertex) -> bool {
    return (bitcast<u32>(v.beta.w) & VERTEX_DELTA) != 0u;
}

fn vkind(v: BdptVertex) -> u32 {
    return bitcast<u32>(v.position.w);
}

// The environment or a directional light.
fn vat_infinity(v: BdptVertex) -> bool {
    let k = vkind(v);
    return (SCENE_HAS_ENVIRONMENT && k == KIND_ENVIRONMENT) || (SCENE_HAS_PUNCTUAL && k == KIND_DIRECTIONAL);
}

// A punctual light's vertex, which no camera subpath reaches and the pinhole cannot see.
fn vdelta_light(v: BdptVertex) -> bool {
    let k = vkind(v);
    return SCENE_HAS_PUNCTUAL && (k == KIND_POINT || k == KIND_DIRECTIONAL);
}

// The area emitter the vertex emits from, or NOT_EMISSIVE.
fn vemitter(v: BdptVertex) -> u32 {
    let k = vkind(v);
    if k == KIND_SURFACE || k == KIND_EMITTER {
        return bitcast<u32>(v.base.w);
    }
    return NOT_EMISSIVE;
}

fn vinteraction(v: BdptVertex) -> Interaction {
    var b = lambertian_bsdf(v.base.xyz);
    if SCENE_HAS_GLOSSY {
        b = base_bsdf(v.base.xyz, v.material.x, v.material.y, v.material.z, v.material.w, bitcast<u32>(v.beta.w) & ((1u << VERTEX_MATERIAL_SHIFT) - 1u));
    }
    let bits = bitcast<u32>(v.beta.w);
    let material = (bits & ~(VERTEX_DELTA | VERTEX_BACK)) >> VERTEX_MATERIAL_SHIFT;
    // The extensions are the material's at the vertex's texture coordinates: read again
    // rather than stored with every vertex.
    if SCENE_HAS_EXTENSIONS {
        let m = load_surface_material(material);
        b = with_extensions(b, m, v.uv);
        if SCENE_HAS_NORMAL_MAPS && m.layer_textures_3.y >= 0 {
            let xy = unpack2x16snorm(bitcast<u32>(v.ns.w));
            b.coat_normal = normalize(vec3<f32>(xy, sqrt(max(1.0 - dot(xy, xy), 0.0))));
        }
    }
    return Interaction(v.position.xyz, v.ng.xyz, v.ns.xyz, 0u, v.uv, b, true, vec3<f32>(1.0), material, (bits & VERTEX_BACK) != 0u);
}

// xyz: unit direction from a towards b; w: squared distance (1 when either is at infinity).
fn direction(a: BdptVertex, b: BdptVertex) -> vec4<f32> {
    if vat_infinity(b) {
        return vec4<f32>(b.position.xyz, 1.0);
    }
    if vat_infinity(a) {
        return vec4<f32>(-a.position.xyz, 1.0);
    }
    let d = b.position.xyz - a.position.xyz;
    let d2 = dot(d, d);
    return vec4<f32>(d / sqrt(d2), d2);
}

// A solid-angle density at `src` towards `to` in the area measure at `to`.
fn to_area(pdf_dir: f32, src: BdptVertex, to: BdptVertex) -> f32 {
    let w = direction(src, to);
    let k = vkind(to);
    // No direction sample finds a punctual light: s = 0 is no strategy for it.
    if vdelta_light(to) {
        return 0.0;
    }
    if k == KIND_ENVIRONMENT {
        return pdf_dir;
    }
    if k == KIND_CAMERA {
        return pdf_dir / w.w;
    }
    return pdf_dir * abs(dot(to.ng.xyz, w.xyz)) / w.w;
}

// The pinhole's density of direction w (uniform over the film): 1 / (A cos³θ), 0 outside.
fn camera_pdf_dir(w: vec3<f32>) -> f32 {
    let proj = camera_project(params.cam_position.xyz + w);
    if !proj.ok {
        return 0.0;
    }
    let c = proj.cos_theta;
    let area = 4.0 * params.cam_right.w * params.cam_position.w;
    return 1.0 / (area * c * c * c);
}

// Light vertex `light` emitting towards `to`, in the area measure at `to`.
fn pdf_emit(light: BdptVertex, to: BdptVertex) -> f32 {
    let w = direction(light, to).xyz;
    if SCENE_HAS_PUNCTUAL && vkind(light) == KIND_POINT {
        return to_area(light_emission_pdf(load_light(bitcast<u32>(light.base.w)), w), light, to);
    }
    if vat_infinity(light) {
        let r = params.scene_sphere.w;
        let pdf_pos = 1.0 / (PI * r * r);
        if vkind(to) == KIND_SURFACE {
            return pdf_pos * abs(dot(to.ng.xyz, w));
        }
        return pdf_pos;
    }
    let e = vemitter(light);
    if e == NOT_EMISSIVE {
        return 0.0;
    }
    let cos_l = dot(light.ng.xyz, w);
    var pdf_dir = max(cos_l, 0.0) * FRAC_1_PI;
    if load_emitter(e).two_sided != 0u {
        pdf_dir = 0.5 * abs(cos_l) * FRAC_1_PI;
    }
    return to_area(pdf_dir, light, to);
}

// Density of choosing `v` as y0.
fn pdf_emitter_origin(v: BdptVertex) -> f32 {
    if vdelta_light(v) {
        return load_light(bitcast<u32>(v.base.w)).position.w;
    }
    if SCENE_HAS_ENVIRONMENT && vkind(v) == KIND_ENVIRONMENT {
        return params.env_radiance.w * env_pdf(v.position.xyz);
    }
    let e = vemitter(v);
    if e == NOT_EMISSIVE {
        return 0.0;
    }
    return emitter_area_pdf(e);
}

// DELTA (a density of a delta lobe's segment) as 1 (bdpt::remap_delta).
fn remap_delta(p: f32) -> f32 {
    return select(p, 1.0, p == DELTA);
}

fn pdf_ratio(rev: f32, fwd: f32) -> f32 {
    let f = remap_delta(fwd);
    if f > 0.0 {
        return remap_delta(rev) / f;
    }
    return 0.0;
}

// The densities a connection changes, each of the vertex sampled from the other side: of the
// camera endpoint z_{t-1} and the vertex before it, and of the light endpoint y_{s-1} and the
// vertex before it; and the light endpoint's own density (which the connection may have sampled).
struct Reverse {
    pt: f32,
    pt_minus: f32,
    qs: f32,
    qs_minus: f32,
    qs_fwd: f32,
}

// Density of surface vertex `src`, reached from `prev`, sampling `to`.
fn pdf_surface(prev: BdptVertex, src: BdptVertex, to: BdptVertex) -> f32 {
    return to_area(bsdf_pdf(vinteraction(src), direction(src, prev).xyz, direction(src, to).xyz), src, to);
}

fn pdf_camera(to: BdptVertex) -> f32 {
    let z0 = camera_vertex();
    return to_area(camera_pdf_dir(direction(z0, to).xyz), z0, to);
}

// Whether vertex i of subpath `side` (of `n` in the strategy) was left along a delta lobe; the
// connection's endpoint (i = n - 1) scatters through its non-delta lobes.
fn strategy_delta(side: u32, slot: u32, i: u32, n: u32) -> bool {
    return SCENE_HAS_GLOSSY && i + 1u < n && vdelta_at(vertex_index(side, slot, i));
}

// Vertex merging's estimator (params.merge_grid.z, MERGE_NONE for bdpt) and, at sample index
// `sample` (iteration sample + 1), its radius r_i = r_1 · i^((α − 1) / 2) (Merging::radius_at,
// in f32 here) and η = π r_i² N_L, the merges' density factor (reference::vcm::weight).
fn merging() -> u32 {
    return params.merge_grid.z;
}

fn merge_radius(sample: u32) -> f32 {
    let r1 = params.merge.x;
    return max(r1 * pow(f32(sample) + 1.0, params.merge.y), 1e-7 * r1);
}

fn merge_eta(sample: u32) -> f32 {
    if merging() == MERGE_NONE {
        return 0.0;
    }
    let r = merge_radius(sample);
    return PI * r * r * params.merge.z;
}

// The square of a merge's density relative to the connection it extends: (p η)², p the
// density of the merged vertex from the other side (reference::vcm::weight's P_VM = P_VC · p η).
fn merge_term(p: f32, eta: f32) -> f32 {
    let m = remap_delta(p) * eta;
    return m * m;
}

// The part of a strategy's MIS sum that the subpath's vertices up to m decide (written by
// bdpt_shade once vertex m's reverse density `rev` is known): over the strategies that would
// have sampled vertex i <= m from the other side, Σ_i Π_(k=i..m) (p_rev,k / p_fwd,k)², less
// those at a delta vertex (as the sweep of bdpt::mis_weight has them). mis_weight reads it at
// the third vertex from a connection's end, so a weight costs the same whatever the subpaths'
// lengths: a sweep along both subpaths took about a third of bdpt_connect.
// With vertex merging (`eta` > 0) the sum holds the merges too: the merge at vertex i (not x0,
// y0 or a delta vertex) counts merge_term(p_rev,i) times the same product from i + 1 on; bpm
// runs no connection, so only merges count.
fn mis_partial_sum(side: u32, slot: u32, m: u32, v: BdptVertex, rev: f32, eta: f32) -> f32 {
    // The camera's vertex is never sampled from the other side.
    let first = select(0u, 1u, side == 0u);
    if m < first {
        return 0.0;
    }
    var below = 0.0;
    var delta_below = false;
    if m > 0u {
        let j = vertex_index(side, slot, m - 1u);
        delta_below = SCENE_HAS_GLOSSY && vdelta_at(j);
        if m > first {
            below = bdpt_mis[j];
        }
    }
    let delta = SCENE_HAS_GLOSSY && vdelta(v);
    let counts = !delta && !delta_below && merging() != MERGE_BPM;
    let r = pdf_ratio(rev, v.ng.w);
    var sum = r * r * (f32(counts) + below);
    if eta > 0.0 && m >= 1u && !delta {
        sum += merge_term(rev, eta);
    }
    return sum;
}

// bpm and ppm connect nothing: their only strategy besides the merges is s = 0 through delta
// vertices alone, which no merge can make (weight 1; 0 where a camera vertex could merge).
fn emitter_found_through_delta_only(slot: u32, t: u32) -> f32 {
    for (var i = 1u; i + 1u < t; i++) {
        if !vdelta_at(vertex_index(0u, slot, i)) {
            return 0.0;
        }
    }
    return 1.0;
}

// The power-heuristic weight of strategy (s, t) of the subpaths of `slot` (bdpt::mis_weight):
// 1 / Σ_j (p_j / p_s)², the ratios swept along both subpaths from the connection; strategies
// that would connect at a delta vertex take no part. The two vertices at each end take the
// connection's densities (`rev`); the rest of each sweep is mis_partial_sum's. vcm (`eta` of
// the iteration) adds the merges at the connection's two ends and at the vertices next to
// them (reference::vcm::weight, whose sweep this is).
fn mis_weight(slot: u32, s: u32, t: u32, rev: Reverse, eta: f32) -> f32 {
    let merges = merging();
    if merges == MERGE_BPM || merges == MERGE_PPM {
        return emitter_found_through_delta_only(slot, t);
    }
    let vcm = merges == MERGE_VCM;
    var sum = 0.0;
    if t >= 2u {
        let r1 = pdf_ratio(rev.pt, bdpt_vertex_row(vertex_index(0u, slot, t - 1u), BDPT_VERTEX_NG).w);
        let d2 = strategy_delta(0u, slot, t - 2u, t);
        var near = f32(!d2);
        if vcm && t >= 3u && !d2 {
            near += merge_term(rev.pt_minus, eta);
        }
        sum += r1 * r1 * near;
        if t >= 3u {
            let r2 = r1 * pdf_ratio(rev.pt_minus, bdpt_vertex_row(vertex_index(0u, slot, t - 2u), BDPT_VERTEX_NG).w);
            var below = f32(!d2 && !strategy_delta(0u, slot, t - 3u, t));
            if t >= 4u {
                below += bdpt_mis[vertex_index(0u, slot, t - 3u)];
            }
            sum += r2 * r2 * below;
        }
        if vcm && s >= 1u {
            sum += merge_term(rev.pt, eta);
        }
    }
    if s >= 1u {
        let q1 = pdf_ratio(rev.qs, rev.qs_fwd);
        let e2 = s >= 2u && strategy_delta(1u, slot, s - 2u, s);
        var near = f32(!e2);
        if vcm && s >= 3u && !e2 {
            near += merge_term(rev.qs_minus, eta);
        }
        sum += q1 * q1 * near;
        if s >= 2u {
            let q2 = q1 * pdf_ratio(rev.qs_minus, bdpt_vertex_row(vertex_index(1u, slot, s - 2u), BDPT_VERTEX_NG).w);
            var below = f32(!e2 && !(s >= 3u && strategy_delta(1u, slot, s - 3u, s)));
            if s >= 3u {
                below += bdpt_mis[vertex_index(1u, slot, s - 3u)];
            }
            sum += q2 * q2 * below;
        }
        if vcm && s >= 2u {
            sum += merge_term(rev.qs, eta);
        }
    }
    return 1.0 / (1.0 + sum);
}

// One strategy before its MIS weight: its contribution f/p on `pixel`, the shadow ray that decides
// it (origin.w = t_max; 0 when no ray is needed), and the densities its weight needs. Each kind
// computes those with the density functions of its vertices' kinds only (no run-time dispatch
// on kinds, which lavapipe would pay for in every lane).
struct Connection {
    value: vec3<f32>,
    pixel: u32,
    origin: vec4<f32>,
    dir: vec3<f32>,
    rev: Reverse,
    valid: bool,
}

fn no_connection() -> Connection {
    var c: Connection;
    c.valid = false;
    return c;
}

fn connection(value: vec3<f32>, pixel: u32, origin: vec4<f32>, dir: vec3<f32>, rev: Reverse) -> Connection {
    return Connection(value, pixel, origin, dir, rev, true);
}

fn camera_vertex() -> BdptVertex {
    let f = params.cam_forward.xyz;
    return point_vertex(KIND_CAMERA, params.cam_position.xyz, f, vec4<f32>(0.0), NOT_EMISSIVE, vec3<f32>(1.0), 1.0);
}

fn is_zero(v: vec3<f32>) -> bool {
    return all(v == vec3<f32>(0.0));
}

// The strategies (bdpt::connect) come in four kinds, each its own function so that a kernel can
// hold one kind only (shared/strategy.wgsl says why).

// s = 0: the camera subpath's last vertex z_{t-1} is the emitter.
fn connect_s0(slot: u32, t: u32, pixel: u32) -> Connection {
    let pt = load_bdpt_vertex(vertex_index(0u, slot, t - 1u));
    let pm = load_bdpt_vertex(vertex_index(0u, slot, t - 2u));
    var le = vec3<f32>(0.0);
    if SCENE_HAS_ENVIRONMENT && vkind(pt) == KIND_ENVIRONMENT {
        le = env_radiance_from(pt.position.xyz);
    } else if vemitter(pt) != NOT_EMISSIVE {
        let w = direction(pt, pm).xyz;
        le = emitter_radiance(vemitter(pt), pt.ng.xyz, w, pt.uv);
    }
    if is_zero(le) {
        return no_connection();
    }
    // z_{t-1} as y0, and z_{t-2} as the light would sample it.
    let rev = Reverse(pdf_emitter_origin(pt), pdf_emit(pt, pm), 0.0, 0.0, 0.0);
    return connection(pt.beta.xyz * le, pixel, vec4<f32>(0.0), vec3<f32>(0.0), rev);
}

// t = 1: light vertex y_{s-1} seen by the pinhole, splatted where it projects.
fn connect_t1(slot: u32, s: u32) -> Connection {
    let cam = params.cam_position.xyz;
    let qs = load_bdpt_vertex(vertex_index(1u, slot, s - 1u));
    if vdelta_light(qs) {
        return no_connection();
    }
    let z0 = camera_vertex();
    if SCENE_HAS_ENVIRONMENT && vkind(qs) == KIND_ENVIRONMENT {
        let to_env = qs.position.xyz;
        let proj = camera_project(cam + to_env);
        if !proj.ok {
            return no_connection();
        }
        let value = env_radiance_from(to_env) * camera_importance(proj.cos_theta) * proj.cos_theta * qs.beta.xyz;
        let rev = Reverse(0.0, 0.0, pdf_camera(qs), 0.0, qs.ng.w);
        return connection(value, proj.pixel, vec4<f32>(cam, infinity()), to_env, rev);
    }
    let proj = camera_project(qs.position.xyz);
    if !proj.ok {
        return no_connection();
    }
    let to_cam = cam - qs.position.xyz;
    let d2 = dot(to_cam, to_cam);
    let wc = to_cam / sqrt(d2);
    var f: vec3<f32>;
    var cos_q: f32;
    var side = qs.ng.xyz;
    var qs_minus_rev = 0.0;
    if vkind(qs) == KIND_EMITTER {
        let n = qs.ng.xyz;
        if dot(n, wc) <= 0.0 {
            side = -n;
        }
        f = emitter_radiance(vemitter(qs), n, wc, qs.uv);
        cos_q = abs(dot(n, wc));
    } else {
        // Adjoint BSDF: fs · |wo·ns| |wc·ng| / (|wo·ng| |wc·ns|); times |wc·ns| from G.
        let qm = load_bdpt_vertex(vertex_index(1u, slot, s - 2u));
        let wo = direction(qs, qm).xyz;
        let y = vinteraction(qs);
        if bsdf_is_delta(y.bsdf) {
            return no_connection();
        }
        cos_q = abs(dot(wo, y.ns)) * abs(dot(wc, y.ng)) / abs(dot(wo, y.ng));
        f = bsdf_eval(y, wo, wc, true);
        if dot(wc, y.ng) <= 0.0 {
            side = -y.ng;
        }
        qs_minus_rev = pdf_surface(z0, qs, qm);
    }
    if is_zero(f) {
        return no_connection();
    }
    let g = cos_q * proj.cos_theta / d2;
    let value = qs.beta.xyz * f * g * camera_importance(proj.cos_theta);
    let start = offset_ray_origin(qs.position.xyz, side);
    // The camera's density of y_{s-1}; the pinhole's own densities enter no sweep (t = 0 is
    // impossible).
    let rev = Reverse(0.0, 0.0, pdf_camera(qs), qs_minus_rev, qs.ng.w);
    return connection(value, proj.pixel, vec4<f32>(start, 1.0), cam - start, rev);
}

// The densities of s = 1 with the emitter sample y in place of y0.
fn reverse_s1(pt: BdptVertex, pm: BdptVertex, y: BdptVertex) -> Reverse {
    return Reverse(pdf_emit(y, pt), pdf_surface(y, pt, pm), pdf_surface(pm, pt, y), 0.0, y.ng.w);
}

// s = 1, t ≥ 2: next-event estimation at z_{t-1}, path::dims::EMITTER at t - 1.
fn connect_s1(slot: u32, t: u32, pixel: u32, sample: u32) -> Connection {
    let pt = load_bdpt_vertex(vertex_index(0u, slot, t - 1u));
    if vkind(pt) != KIND_SURFACE {
        return no_connection();
    }
    let z = vinteraction(pt);
    if bsdf_is_delta(z.bsdf) {
        return no_connection();
    }
    let pm = load_bdpt_vertex(vertex_index(0u, slot, t - 2u));
    let wo = direction(pt, pm).xyz;
    let u = camera4(pixel, sample, path_dim_emitter(t - 1u));
    let c = connect_emitter(z, wo, u.zxy);
    if !c.valid {
        return no_connection();
    }
    let beta = vec3<f32>(1.0 / c.pdf_emitter);
    var y = point_vertex(KIND_ENVIRONMENT, c.position, c.normal, vec4<f32>(0.0), NOT_EMISSIVE, beta, c.pdf_emitter);
    if is_punctual(c.emitter) {
        let li = c.emitter - params.emitter_count;
        let kind = select(KIND_POINT, KIND_DIRECTIONAL, light_kind(load_light(li)) == LIGHT_DIRECTIONAL);
        y = point_vertex(kind, c.position, c.normal, vec4<f32>(0.0), li, beta, c.pdf_emitter);
    } else if is_area_emitter(c.emitter) {
        y = point_vertex(KIND_EMITTER, c.position, c.normal, vec4<f32>(0.0), c.emitter, beta, c.pdf_emitter);
    }
    return connection(pt.beta.xyz * c.value, pixel, c.origin, c.dir, reverse_s1(pt, pm, y));
}

// s, t ≥ 2: y_{s-1} and z_{t-1} joined by a shadow ray.
// Tracer::transmittance_between: Beer-Lambert along a connection that leaves either surface
// point into its absorbing volume (the back of its surface).
fn transmittance_between(a: Interaction, b: Interaction) -> vec3<f32> {
    let d = b.position - a.position;
    let sa = load_surface_material(a.material).absorption.xyz;
    if dot(d, select(a.ng, -a.ng, a.back)) < 0.0 && any(sa > vec3<f32>(0.0)) {
        return beer_lambert(sa, length(d));
    }
    let sb = load_surface_material(b.material).absorption.xyz;
    if dot(-d, select(b.ng, -b.ng, b.back)) < 0.0 && any(sb > vec3<f32>(0.0)) {
        return beer_lambert(sb, length(d));
    }
    return vec3<f32>(1.0);
}

fn connect_st(slot: u32, s: u32, t: u32, pixel: u32) -> Connection {
    let pt = load_bdpt_vertex(vertex_index(0u, slot, t - 1u));
    if vkind(pt) != KIND_SURFACE {
        return no_connection();
    }
    let z = vinteraction(pt);
    let qs = load_bdpt_vertex(vertex_index(1u, slot, s - 1u));
    let y = vinteraction(qs);
    if bsdf_is_delta(z.bsdf) || bsdf_is_delta(y.bsdf) {
        return no_connection();
    }
    let d = y.position - z.position;
    let d2 = dot(d, d);
    let w = d / sqrt(d2);
    let pm = load_bdpt_vertex(vertex_index(0u, slot, t - 2u));
    let qm = load_bdpt_vertex(vertex_index(1u, slot, s - 2u));
    let wo_z = direction(pt, pm).xyz;
    let wo = direction(qs, qm).xyz;
    let fs_z = bsdf_eval(z, wo_z, w, false);
    let fs_y = bsdf_eval(y, wo, -w, true);
    let cos_z = abs(dot(w, z.ns));
    if is_zero(fs_z) || is_zero(fs_y) || d2 <= 0.0 {
        return no_connection();
    }
    // The light side in importance mode: adjoint correction times |w·ns| from G.
    let cos_y = abs(dot(wo, y.ns)) * abs(dot(w, y.ng)) / abs(dot(wo, y.ng));
    let g = cos_z * cos_y / d2;
    var value = qs.beta.xyz * fs_y * g * fs_z * pt.beta.xyz;
    if SCENE_HAS_VOLUMES {
        value *= transmittance_between(z, y);
    }
    let start = offset_towards(z, w);
    let end = offset_towards(y, -w);
    let rev = Reverse(pdf_surface(qm, qs, pt), pdf_surface(qs, pt, pm), pdf_surface(pm, pt, qs), pdf_surface(pt, qs, qm), qs.ng.w);
    return connection(value, pixel, vec4<f32>(start, 1.0), end - start, rev);
}
