// bdpt_connect_st: the bdpt strategies with s, t ≥ 2 (two subpath vertices joined) (shared/strategy.wgsl).
#import strategy

@compute @workgroup_size(WORKGROUP_SIZE)
fn bdpt_connect_st(@builtin(global_invocation_id) id: vec3<u32>, @builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    connect_strategies(id.x, group.x, groups.x, STRATEGY_ST);
}

fn strategy_connection(slot: u32, s: u32, t: u32, pixel: u32) -> Connection {
    return connect_st(slot, s, t, pixel);
}
