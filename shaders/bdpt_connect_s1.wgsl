// bdpt_connect_s1: the bdpt strategies with s = 1 and t ≥ 2 (an emitter sample) (shared/strategy.wgsl).
#import strategy

@compute @workgroup_size(WORKGROUP_SIZE)
fn bdpt_connect_s1(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    connect_strategies(id.x, group.x, groups.x, STRATEGY_S1);
}

fn strategy_connection(slot: u32, s: u32, t: u32, pixel: u32) -> Connection {
    return connect_s1(slot, t, pixel, tile_sample(slot));
}
