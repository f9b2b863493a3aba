// bdpt_generate: z0 and y0 of every slot of the tile at its sample (tile.wgsl; bdpt::camera_subpath and
// bdpt::light_subpath at their start), and their first rays in the queue. Rays r < count are
// camera subpaths, r ≥ count light subpaths; push.count is 2 × the tile's paths. push.b = 1:
// the light subpaths alone (vertex merging's light vertices of a split image, schedule::bdpt).
#import bdpt
#import tile

override WORKGROUP_SIZE: u32 = 64u;

// Ray r into bounce 0's queue, at the end of workgroup `group` of `groups` (shared/queue.wgsl).
fn push_ray(r: u32, origin: vec3<f32>, dir: vec3<f32>, pdf_dir: f32, beta: vec3<f32>, beta0: f32, group: u32, groups: u32) {
    ray_origin[r] = vec4<f32>(origin, 0.0);
    // w: solid-angle density of the direction (0 from the environment's disk).
    ray_dir[r] = vec4<f32>(dir, pdf_dir);
    throughput[r] = vec4<f32>(beta, beta0);
    let q = queue_append(0u, push.count, group, groups);
    ray_queue[q] = r;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn bdpt_generate(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let count = push.count / 2u;
    let slot = id.x;
    if slot >= count {
        return;
    }
    let pixel = tile_pixel(slot);
    let sample = tile_sample(slot);

    // Camera: z0 and the ray through the jittered pixel position (path::dims::CAMERA).
    store_bdpt_vertex(vertex_index(0u, slot, 0u), camera_vertex());
    bdpt_lengths[slot] = 1u;
    let jitter = camera4(pixel, sample, PATH_DIM_CAMERA);
    let dir = camera_ray_direction(f32(pixel % params.width) + jitter.x, f32(pixel / params.width) + jitter.y);
    if push.b == 0u {
        push_ray(slot, params.cam_position.xyz, dir, camera_pdf_dir(dir), vec3<f32>(1.0), 1.0, group.x, groups.x);
    }

    // Light: y0 by power, then the emission direction (light::dims shifted by LIGHT_BASE).
    bdpt_lengths[count + slot] = 0u;
    if params.emitter_count + params.lights.x + params.has_environment == 0u {
        return;
    }
    let u = light4(pixel, sample, LIGHT_BASE + LIGHT_DIM_EMITTER);
    let ud = light4(pixel, sample, LIGHT_BASE + LIGHT_DIM_EMISSION_DIR);
    let e = sample_emitter(u.zxy);
    let y0_index = vertex_index(1u, slot, 0u);
    bdpt_lengths[count + slot] = 1u;
    if is_punctual(e.emitter) {
        let li = e.emitter - params.emitter_count;
        let l = load_light(li);
        if light_kind(l) == LIGHT_DIRECTIONAL {
            store_bdpt_vertex(y0_index, point_vertex(KIND_DIRECTIONAL, -l.direction.xyz, l.direction.xyz, vec4<f32>(0.0), li, vec3<f32>(1.0 / e.pdf), e.pdf));
            if params.max_depth < 2u {
                return;
            }
            let r = params.scene_sphere.w;
            let origin = disk_origin(params.scene_sphere.xyz, r, -l.direction.xyz, ud.xy);
            let beta = l.intensity.xyz * (PI * r * r) / e.pdf;
            // pdf_emit gives y1 its density from the disk.
            push_ray(count + slot, origin, l.direction.xyz, 0.0, beta, max_component(beta), group.x, groups.x);
        } else {
            store_bdpt_vertex(y0_index, point_vertex(KIND_POINT, l.position.xyz, l.direction.xyz, vec4<f32>(0.0), li, vec3<f32>(1.0 / e.pdf), e.pdf));
            let em = light_sample_emission(l, ud.xy);
            let i = light_intensity_towards(l, em.xyz);
            if !(em.w > 0.0) || is_zero(i) || params.max_depth < 2u {
                return;
            }
            let beta = i / (e.pdf * em.w);
            push_ray(count + slot, l.position.xyz, em.xyz, em.w, beta, max_component(beta), group.x, groups.x);
        }
    } else if is_area_emitter(e.emitter) {
        store_bdpt_vertex(y0_index, point_vertex(KIND_EMITTER, e.position, e.normal, e.uv, e.emitter, vec3<f32>(1.0 / e.pdf), e.pdf));
        var side = e.normal;
        var side_pdf = 1.0;
        if e.record.two_sided != 0u {
            side_pdf = 0.5;
            if !(u.w < 0.5) {
                side = -e.normal;
            }
        }
        let local = cosine_hemisphere(ud.xy);
        let d = frame_to_world(side, local);
        let pdf_dir = side_pdf * local.z * FRAC_1_PI;
        if pdf_dir <= 0.0 || params.max_depth < 2u {
            return;
        }
        let beta = emitted(e.record, side, d, e.uv) * local.z / (e.pdf * pdf_dir);
        push_ray(count + slot, offset_ray_origin(e.position, side), d, pdf_dir, beta, max_component(beta), group.x, groups.x);
    } else {
        let es = env_sample(u.xy);
        let to_env = es.dir;
        let pdf_dir = e.pdf * es.pdf;
        let le = env_radiance_from(to_env);
        if is_zero(le) || !(pdf_dir > 0.0) {
            bdpt_lengths[count + slot] = 0u; // as the CPU's: no light subpath
            return;
        }
        store_bdpt_vertex(y0_index, point_vertex(KIND_ENVIRONMENT, to_env, -to_env, vec4<f32>(0.0), NOT_EMISSIVE, vec3<f32>(1.0 / pdf_dir), pdf_dir));
        if params.max_depth < 2u {
            return;
        }
        let r = params.scene_sphere.w;
        let pdf_pos = 1.0 / (PI * r * r);
        let origin = disk_origin(params.scene_sphere.xyz, r, to_env, ud.xy);
        let beta = le / (pdf_pos * pdf_dir);
        push_ray(count + slot, origin, -to_env, 0.0, beta, max_component(beta), group.x, groups.x);
    }
}
