// The pinhole camera of src/scene/camera.rs.

// Unit direction through film position (fx, fy) in pixels (x right, y down from the top).
fn camera_ray_direction(fx: f32, fy: f32) -> vec3<f32> {
    let x = (2.0 * fx / f32(params.width) - 1.0) * params.cam_right.w;
    let y = (1.0 - 2.0 * fy / f32(params.height)) * params.cam_position.w;
    return normalize(params.cam_right.xyz * x + params.cam_up.xyz * y + params.cam_forward.xyz);
}

// The pixel that sees `p` and cos θ to the camera axis (Camera::project); ok = false outside.
struct Projection {
    pixel: u32,
    cos_theta: f32,
    ok: bool,
}

fn camera_project(p: vec3<f32>) -> Projection {
    var out = Projection(0u, 0.0, false);
    let d = p - params.cam_position.xyz;
    let z = dot(d, params.cam_forward.xyz);
    if z <= 0.0 {
        return out;
    }
    let x = dot(d, params.cam_right.xyz) / (z * params.cam_right.w);
    let y = dot(d, params.cam_up.xyz) / (z * params.cam_position.w);
    let fx = 0.5 * (x + 1.0) * f32(params.width);
    let fy = 0.5 * (1.0 - y) * f32(params.height);
    if !(fx >= 0.0 && fx < f32(params.width) && fy >= 0.0 && fy < f32(params.height)) {
        return out;
    }
    out.pixel = u32(fy) * params.width + u32(fx);
    out.cos_theta = z / length(d);
    out.ok = true;
    return out;
}

// Pinhole importance over the whole sensor, We = 1 / (A cos⁴θ) (Camera::importance).
fn camera_importance(cos_theta: f32) -> f32 {
    let c2 = cos_theta * cos_theta;
    let area = 4.0 * params.cam_right.w * params.cam_position.w;
    return 1.0 / (area * c2 * c2);
}
