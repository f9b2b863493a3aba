// Camera connections of light paths, and bdpt's contributions counted by strategy.
#import film

// A camera connection of light vertex y_k to test in light_connect, from workgroup `group` of
// `groups`: the splat lands on `pixel` if the segment is free.
fn push_connection(k: u32, origin: vec3<f32>, dir: vec3<f32>, t_max: f32, value: vec3<f32>, pixel: u32, group: u32, groups: u32) {
    let record = queue_append(SHADOW_COUNTERS + k, push.count, group, groups);
    shadow_origin[record] = vec4<f32>(origin, t_max);
    shadow_dir[record] = vec4<f32>(dir, 0.0);
    shadow_value[record] = vec4<f32>(value, bitcast<f32>(pixel));
}

// A bdpt contribution of strategy `strategy` (bdpt::strategy_index), counted per strategy in
// copy `copy` (0 or 1) of the counts: each half of a dispatch's workgroups (a lavapipe thread
// each) counts in a copy of its own, cache lines apart, so that the threads' locked adds do
// not pull one line back and forth (the host adds the copies, wavefront::run).
fn splat_strategy(pixel: u32, value: vec3<f32>, strategy: u32, copy: u32) {
    if splat(pixel, value) {
        atomicAdd(&strategy_counts[copy * params.bdpt.x + strategy], 1u);
    }
}

// A bdpt connection for light_connect: as push_connection, with the strategy to count
// (stored + 1 in the direction's w; light tracing leaves it 0 and counts nothing). The records
// of a path length come from several dispatches, each appending at the queue's two ends (of
// (max_depth + 1) × push.count entries, what a path length's connections may need), so that
// lavapipe's two threads write to cache lines of their own.
fn push_strategy_ray(k: u32, origin: vec3<f32>, dir: vec3<f32>, t_max: f32, value: vec3<f32>, pixel: u32, strategy: u32, group: u32, groups: u32) {
    let record = queue_append(SHADOW_COUNTERS + k, (params.max_depth + 1u) * push.count, group, groups);
    shadow_origin[record] = vec4<f32>(origin, t_max);
    shadow_dir[record] = vec4<f32>(dir, bitcast<f32>(strategy + 1u));
    shadow_value[record] = vec4<f32>(value, bitcast<f32>(pixel));
}
