// bdpt_connect: every strategy (s, t) of paths of k = push.b + 1 segments, one thread per
// (s, slot): its MIS-weighted contribution (shared/bdpt.wgsl). s = 0 needs no ray and splats at
// once; the others queue a shadow ray for light_connect, which splats them when the segment is
// free. Every contribution goes through the deterministic splat film (t = 1 lands anywhere).
#import bdpt
#import splat

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn bdpt_connect(@builtin(global_invocation_id) id: vec3<u32>) {
    let count = push.count;
    let k = push.b + 1u;
    if id.x >= (k + 1u) * count {
        return;
    }
    let s = id.x / count;
    let slot = id.x % count;
    let t = k + 1u - s;
    if t > bdpt_lengths[slot] || s > bdpt_lengths[count + slot] {
        return;
    }
    let cb = vertex_index(0u, slot, 0u, count);
    let lb = vertex_index(1u, slot, 0u, count);
    let c = evaluate_strategy(lb, cb, s, t, push.first_pixel + slot, push.a);
    if !c.valid {
        return;
    }
    // strategy_index(s, t) = (k - 1)(k + 2) / 2 + s.
    let strategy = (k - 1u) * (k + 2u) / 2u + s;
    if c.origin.w == 0.0 {
        splat_strategy(c.pixel, c.value, strategy);
    } else {
        push_strategy_ray(push.b, c.origin.xyz, c.dir, c.origin.w, c.value, c.pixel, strategy);
    }
}
