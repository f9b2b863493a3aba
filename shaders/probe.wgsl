// probe: the shipping shared functions evaluated on inputs the host chose, so that a test can
// hold each to its Rust counterpart (src/wavefront/probe.rs, tests/probe.rs). It borrows the
// wavefront's buffers, which no stage uses between renders: case i reads PROBE_IN_ROWS rows from
// shadow_origin and writes PROBE_OUT_ROWS rows to shadow_value; bdpt's subpath vertices come
// row by row in shadow_dir. Three phases (push.a), one dispatch each:
// - PROBE_PHASE_VERTICES: row i of shadow_dir into the vertex table, the vertices in the order
//   (slot, side, vertex);
// - PROBE_PHASE_MIS_SUMS: per (slot, side), bdpt_mis as bdpt_shade leaves it (mis_partial_sum),
//   with the reverse density the host put in each vertex's ns.w;
// - otherwise: case i by its code (in row 0, x).
#import bdpt
#import sampler

override WORKGROUP_SIZE: u32 = 64u;
// The layout of the cases and their codes, set by src/wavefront/probe.rs; the defaults only let
// the file compile on its own (tests/gpu_shaders.rs).
override PROBE_IN_ROWS: u32 = 6u;
override PROBE_OUT_ROWS: u32 = 4u;
override PROBE_PHASE_VERTICES: u32 = 0u;
override PROBE_PHASE_MIS_SUMS: u32 = 1u;
override PROBE_BSDF: u32 = 1u;
override PROBE_ENVIRONMENT: u32 = 2u;
override PROBE_EMITTER_SAMPLE: u32 = 3u;
override PROBE_EMITTER_SELECT: u32 = 4u;
override PROBE_LIGHT: u32 = 5u;
override PROBE_STRATEGY: u32 = 6u;
override PROBE_SOBOL: u32 = 7u;
override PROBE_STREAM: u32 = 8u;
// The probe is five kernels (src/wavefront/probe/device.rs): one for the phases and every case
// but bdpt's strategies, and one per connection of those (`if` on these folds away, so that no
// kernel holds the whole of bdpt: the one kernel it was took lavapipe 240 s to compile cold).
override PROBE_CONNECT_S0: bool = false;
override PROBE_CONNECT_T1: bool = false;
override PROBE_CONNECT_S1: bool = false;
override PROBE_CONNECT_ST: bool = false;

@compute @workgroup_size(WORKGROUP_SIZE)
fn probe(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= push.count {
        return;
    }
    if PROBE_CONNECT_S0 || PROBE_CONNECT_T1 || PROBE_CONNECT_S1 || PROBE_CONNECT_ST {
        // A strategy's kernel runs the cases' phase alone.
        probe_case(i);
    } else if push.a == PROBE_PHASE_VERTICES {
        probe_store_vertex_row(i);
    } else if push.a == PROBE_PHASE_MIS_SUMS {
        probe_mis_sums(i / 2u, i % 2u);
    } else {
        probe_case(i);
    }
}

fn probe_store_vertex_row(i: u32) {
    let vertices = params.max_depth + 1u;
    let v = i / BDPT_VERTEX_ROWS;
    let slot = v / (2u * vertices);
    let side = (v / vertices) % 2u;
    let index = vertex_index(side, slot, v % vertices);
    store_bdpt_row(BDPT_VERTEX_ROWS * index + i % BDPT_VERTEX_ROWS, bitcast<vec4<u32>>(shadow_dir[i]));
}

// In vertex order, as each bdpt_shade step writes the one before the vertex it finds.
fn probe_mis_sums(slot: u32, side: u32) {
    for (var m = 0u; m < params.max_depth; m++) {
        let index = vertex_index(side, slot, m);
        let v = load_bdpt_vertex(index);
        bdpt_mis[index] = mis_partial_sum(side, slot, m, v, v.ns.w, 0.0);
    }
}

fn probe_in(i: u32, row: u32) -> vec4<f32> {
    return shadow_origin[PROBE_IN_ROWS * i + row];
}

fn probe_out(i: u32, row: u32, value: vec4<f32>) {
    shadow_value[PROBE_OUT_ROWS * i + row] = value;
}

fn probe_case(i: u32) {
    let code = bitcast<u32>(probe_in(i, 0u).x);
    if PROBE_CONNECT_S0 || PROBE_CONNECT_T1 || PROBE_CONNECT_S1 || PROBE_CONNECT_ST {
        if code == PROBE_STRATEGY {
            probe_strategy(i);
        }
    } else if code == PROBE_BSDF {
        probe_bsdf(i);
    } else if code == PROBE_ENVIRONMENT {
        probe_environment(i);
    } else if code == PROBE_EMITTER_SAMPLE {
        probe_emitter_sample(i);
    } else if code == PROBE_EMITTER_SELECT {
        probe_emitter_select(i);
    } else if code == PROBE_LIGHT {
        probe_light(i);
    } else if code == PROBE_SOBOL {
        probe_sobol(i);
    } else if code == PROBE_STREAM {
        probe_stream(i);
    }
}

fn probe_flags(valid: bool, delta: bool) -> f32 {
    return bitcast<f32>(u32(valid) | (u32(delta) << 1u));
}

// Rows: 0 (code, importance), 1 (base colour, metallic), 2 (α, transmission, η, flags),
// 3 wo, 4 wi, 5 u, 6 (specular F0, F90), 7 (coat, coat α, film weight, film ior), 8 (coat
// normal, film thickness). Out: (f, pdf) at wi; the sample's (wi, pdf) and (weight, flags).
fn probe_bsdf(i: u32) {
    let importance = probe_in(i, 0u).y != 0.0;
    let c = probe_in(i, 1u);
    let m = probe_in(i, 2u);
    var b = base_bsdf(c.xyz, c.w, m.x, m.y, m.z, bitcast<u32>(m.w));
    let sp = probe_in(i, 6u);
    let layers = probe_in(i, 7u);
    b.specular_f0 = sp.xyz;
    b.specular_f90 = sp.w;
    b.coat = layers.x;
    b.coat_alpha = layers.y;
    b.iridescence = layers.z;
    b.iridescence_ior = layers.w;
    let coat_film = probe_in(i, 8u);
    b.coat_normal = coat_film.xyz;
    b.iridescence_thickness = coat_film.w;
    let wo = probe_in(i, 3u).xyz;
    let wi = probe_in(i, 4u).xyz;
    probe_out(i, 0u, vec4<f32>(bsdf_local_eval(b, wo, wi, importance), bsdf_local_pdf(b, wo, wi)));
    let s = bsdf_local_sample(b, wo, probe_in(i, 5u).xyz, importance);
    probe_out(i, 1u, vec4<f32>(s.wi, s.pdf));
    probe_out(i, 2u, vec4<f32>(s.weight, probe_flags(s.valid, s.delta)));
}

// Rows: 1 a direction d, 2 u. Out: (radiance from d, pdf of d); the sample (direction, pdf).
fn probe_environment(i: u32) {
    let d = probe_in(i, 1u).xyz;
    probe_out(i, 0u, vec4<f32>(env_radiance_from(d), env_pdf(d)));
    let s = env_sample(probe_in(i, 2u).xy);
    probe_out(i, 1u, vec4<f32>(s.dir, s.pdf));
}

// Row 1: u. Out: (emitter index, pdf), the position and the normal.
fn probe_emitter_sample(i: u32) {
    let s = sample_emitter(probe_in(i, 1u).xyz);
    probe_out(i, 0u, vec4<f32>(bitcast<f32>(s.emitter), s.pdf, 0.0, 0.0));
    probe_out(i, 1u, vec4<f32>(s.position, 0.0));
    probe_out(i, 2u, vec4<f32>(s.normal, 0.0));
}

// Row 1: the entry of the emitters' distribution. Out: the probability of choosing it, and for
// an area emitter its density per unit area.
fn probe_emitter_select(i: u32) {
    let e = bitcast<u32>(probe_in(i, 1u).x);
    var out = vec4<f32>(0.0);
    if is_punctual(e) {
        out.x = load_light(e - params.emitter_count).position.w;
    } else if is_area_emitter(e) {
        out = vec4<f32>(load_emitter(e).pdf_select, emitter_area_pdf(e), 0.0, 0.0);
    } else {
        out.x = params.env_radiance.w;
    }
    probe_out(i, 0u, out);
}

// Rows: 1 (light, u), 2 a direction w. Out: (intensity towards w, emission pdf of w); the
// emission sample (direction, pdf).
fn probe_light(i: u32) {
    let r = probe_in(i, 1u);
    let l = load_light(bitcast<u32>(r.x));
    let w = probe_in(i, 2u).xyz;
    probe_out(i, 0u, vec4<f32>(light_intensity_towards(l, w), light_emission_pdf(l, w)));
    probe_out(i, 1u, light_sample_emission(l, r.yz));
}

// Row 1: (slot, s, t, pixel) and row 2: (sample). Out: (MIS weight, flags, pixel) and the value,
// as bdpt_connect_* take them (shared/strategy.wgsl's connect_entry).
fn probe_strategy(i: u32) {
    let r = bitcast<vec4<u32>>(probe_in(i, 1u));
    let slot = r.x;
    let s = r.y;
    let t = r.z;
    let pixel = r.w;
    // The kernel of this case's connection computes it: s = 0, else t = 1, else s = 1, else
    // the rest.
    var c: Connection;
    if PROBE_CONNECT_S0 {
        if s != 0u {
            return;
        }
        c = connect_s0(slot, t, pixel);
    } else if PROBE_CONNECT_T1 {
        if s == 0u || t != 1u {
            return;
        }
        c = connect_t1(slot, s);
    } else if PROBE_CONNECT_S1 {
        if s != 1u || t == 1u {
            return;
        }
        c = connect_s1(slot, t, pixel, bitcast<u32>(probe_in(i, 2u).x));
    } else {
        if s < 2u || t == 1u {
            return;
        }
        c = connect_st(slot, s, t, pixel);
    }
    var weight = 0.0;
    if c.valid {
        weight = mis_weight(slot, s, t, c.rev, 0.0);
    }
    probe_out(i, 0u, vec4<f32>(weight, probe_flags(c.valid, false), bitcast<f32>(c.pixel), 0.0));
    probe_out(i, 1u, vec4<f32>(c.value, 0.0));
}

// Rows: 1 (index, shuffle, scramble 0, scramble 1), 2 (scramble 2, scramble 3). Out: each
// dimension's 32 bits as two 16-bit halves (exact in f32), two dimensions a row.
fn probe_sobol(i: u32) {
    let a = bitcast<vec4<u32>>(probe_in(i, 1u));
    let b = bitcast<vec4<u32>>(probe_in(i, 2u));
    probe_out_bits(i, sobol_shuffled_scrambled4(a.x, a.y, vec4<u32>(a.z, a.w, b.x, b.y)));
}

// Rows: 1 (sampler kind, log2 budget, width, height), 2 (seed, light?, index, k), 3 (group).
// Out: the stream's four words for the group, as 16-bit halves.
fn probe_stream(i: u32) {
    let a = bitcast<vec4<u32>>(probe_in(i, 1u));
    let b = bitcast<vec4<u32>>(probe_in(i, 2u));
    let group = bitcast<u32>(probe_in(i, 3u).x);
    var s = camera_stream_of(a.x, a.y, a.z, a.w, b.z, b.w);
    if b.y != 0u {
        s = light_stream_of(a.x, a.z * a.w, b.z, b.w);
    }
    probe_out_bits(i, stream_bits4(s, group, b.x));
}

// Four words as 16-bit halves (exact in f32): rows 0 and 1.
fn probe_out_bits(i: u32, v: vec4<u32>) {
    let hi = vec4<f32>(v >> vec4<u32>(16u));
    let lo = vec4<f32>(v & vec4<u32>(0xffffu));
    probe_out(i, 0u, vec4<f32>(hi.x, lo.x, hi.y, lo.y));
    probe_out(i, 1u, vec4<f32>(hi.z, lo.z, hi.w, lo.w));
}
