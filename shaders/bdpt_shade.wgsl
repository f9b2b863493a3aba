// bdpt_shade: the vertex that each queued ray found (bounce push.b), stored in its subpath with
// its forward density and the reverse density of the vertex before; then the next direction by
// BSDF sampling (importance mode with the adjoint correction on light subpaths) and Russian
// roulette, as bdpt::camera_subpath and bdpt::light_subpath. push.count is 2 × the tile's paths.
#import bdpt
#import tile

override WORKGROUP_SIZE: u32 = 64u;
// The wavefront schedule: bdpt_shade finds each ray's closest hit itself (shared/bvh.wgsl's
// ray_hit); the staged one runs extend first.
override EXTEND: bool = false;

@compute @workgroup_size(WORKGROUP_SIZE)
fn bdpt_shade(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let n = queue_length(push.b);
    let split = queue_split(push.b);
    let root = load_root();
    for (var round = 0u; ; round++) {
        let items = claim_items(id.x, round, group.x, groups.x, claim_counter(CLAIM_SHADE, push.b), split, n);
        if items.first >= items.end {
            break;
        }
        for (var i = items.first; i < items.end; i += items.step) {
            bdpt_shade_ray(push.b, i, group.x, groups.x, root);
        }
    }
}

// The vertex that ray `item` of the bounce's queue found; `group` of `groups` picks the end of the
// queue it appends to.
fn bdpt_shade_ray(bounce: u32, item: u32, group: u32, groups: u32, root: WideNode) {
    let r = ray_queue[(bounce % 2u) * push.count + queue_entry(bounce, item, push.count)];
    let count = push.count / 2u;
    let light = r >= count;
    let side = u32(light);
    let slot = r - side * count;
    let pixel = tile_pixel(slot);
    let sample = tile_sample(slot);
    // The new vertex is number i of its subpath.
    let i = bounce + 1u;
    let prev_index = vertex_index(side, slot, bounce);
    let index = vertex_index(side, slot, i);
    let prev = load_bdpt_vertex(prev_index);
    let dir = ray_dir[r].xyz;
    let pdf_dir = ray_dir[r].w;
    var beta = throughput[r].xyz;
    // The roulette's reference: the light subpath's first throughput, or the camera subpath's
    // reference::radiance_reference.
    var beta0 = throughput[r].w;
    let hit = ray_hit(r, EXTEND, root);

    if hit.triangle == MISS {
        // A camera subpath that leaves the scene ends on the environment.
        if !light && SCENE_HAS_ENVIRONMENT {
            var env = point_vertex(KIND_ENVIRONMENT, dir, -dir, vec4<f32>(0.0), NOT_EMISSIVE, beta, pdf_dir);
            if vdelta(prev) {
                env.ng.w = DELTA;
            }
            store_bdpt_vertex(index, env);
            bdpt_camera_emits[index] = 1u;
            bdpt_lengths[r] = i + 1u;
        }
        return;
    }
    let x = interaction(hit, dir);
    if !x.scatters {
        return; // a one-sided back face
    }
    beta *= x.transmittance;
    var v = surface_vertex(x, beta);
    if vat_infinity(prev) {
        v.ng.w = pdf_emit(prev, v);
    } else if SCENE_HAS_GLOSSY && vdelta(prev) {
        v.ng.w = DELTA;
    } else {
        v.ng.w = to_area(pdf_dir, prev, v);
    }
    let wo = -dir;
    store_bdpt_vertex(index, v);
    if !light {
        bdpt_camera_emits[index] = u32(vemitter(v) != NOT_EMISSIVE);
    }
    bdpt_lengths[r] = i + 1u;

    var bs: BsdfSample;
    if light {
        if i + 1u >= params.max_depth {
            return;
        }
        // light::dims::BSDF: [u, v, roulette, lobe]; importance mode.
        let ub = light4(pixel, sample, LIGHT_BASE + light_dim_bsdf(i));
        bs = bsdf_sample(x, wo, ub.xyw, true);
        if !bs.valid {
            return;
        }
        beta *= bs.weight;
        if i + 1u >= RR_DEPTH {
            let q = min(max_component(beta) / beta0, 0.95);
            if ub.z >= q {
                return;
            }
            beta /= q;
        }
    } else {
        if i >= params.max_depth {
            return;
        }
        // path::dims: EMITTER holds the roulette number.
        let u = camera4(pixel, sample, path_dim_emitter(i));
        let ub = camera4(pixel, sample, path_dim_bsdf(i));
        bs = bsdf_sample(x, wo, ub.xyz, false);
        if !bs.valid {
            return;
        }
        beta *= bs.weight;
        beta0 = radiance_reference(beta0, x, bs.wi);
        if i >= RR_DEPTH {
            let q = min(max_component(beta) / beta0, 0.95);
            if u.w >= q {
                return;
            }
            beta /= q;
        }
    }
    // The previous vertex as this one samples it from the new direction (bdpt::store_reverse),
    // and whether the new direction is a delta lobe's.
    var prev_rev: f32;
    if SCENE_HAS_GLOSSY && bs.delta {
        // No direction finds a punctual light, not even a delta lobe's (to_area gives 0 too).
        prev_rev = select(DELTA, 0.0, vdelta_light(prev));
        store_bdpt_vertex_row(index, BDPT_VERTEX_BETA, vec4<f32>(v.beta.xyz, bitcast<f32>(bitcast<u32>(v.beta.w) | VERTEX_DELTA)));
    } else {
        prev_rev = to_area(bsdf_pdf(x, bs.wi, wo), v, prev);
    }
    bdpt_mis[prev_index] = mis_partial_sum(side, slot, bounce, prev, prev_rev, merge_eta(sample));
    ray_origin[r] = vec4<f32>(offset_towards(x, bs.wi), 0.0);
    ray_dir[r] = vec4<f32>(bs.wi, bs.pdf);
    throughput[r] = vec4<f32>(beta, beta0);
    let next = queue_append(bounce + 1u, push.count, group, groups);
    ray_queue[((bounce + 1u) % 2u) * push.count + next] = r;
}
