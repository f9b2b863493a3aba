// The pinhole camera of src/scene/camera.rs.

// Unit direction through film position (fx, fy) in pixels (x right, y down from the top).
fn camera_ray_direction(fx: f32, fy: f32) -> vec3<f32> {
    let x = (2.0 * fx / f32(params.width) - 1.0) * params.cam_right.w;
    let y = (1.0 - 2.0 * fy / f32(params.height)) * params.cam_position.w;
    return normalize(params.cam_right.xyz * x + params.cam_up.xyz * y + params.cam_forward.xyz);
}
