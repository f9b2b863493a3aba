// bvh_test: random rays through the 4-wide BVH, for the test that holds the GPU's traversal to
// the CPU BVH's (tests/gpu_path.rs). Ray i starts inside the scene's bounding sphere
// (params.scene_sphere) and points anywhere; it writes the ray, its closest hit, and whether
// any_hit finds a surface before half the closest hit's distance and before just past it.
#import bvh
#import warp
#import rng

override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn bvh_test(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= push.count {
        return;
    }
    let u = sample4(i, 0u, 0u, params.seed);
    let v = sample4(i, 0u, 1u, params.seed);
    let sphere = params.scene_sphere;
    let origin = sphere.xyz + sphere.w * u.z * uniform_sphere(u.xy);
    let dir = uniform_sphere(v.xy);
    let root = load_root();
    let h = closest_hit(root, origin, dir, infinity());
    ray_origin[i] = vec4<f32>(origin, 0.0);
    ray_dir[i] = vec4<f32>(dir, 0.0);
    hits[i] = vec4<f32>(h.t, h.b1, h.b2, bitcast<f32>(h.triangle));
    var before_half = 0.0;
    var before_end = 0.0;
    if h.triangle != MISS {
        before_half = f32(any_hit(root, origin, dir, 0.5 * h.t));
        before_end = f32(any_hit(root, origin, dir, 1.001 * h.t));
    }
    shadow_value[i] = vec4<f32>(before_half, before_end, 0.0, 0.0);
}
