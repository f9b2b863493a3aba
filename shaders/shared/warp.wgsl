// Warps of src/sampling/warp.rs, operation for operation.

fn concentric_disk(u: vec2<f32>) -> vec2<f32> {
    let a = 2.0 * u.x - 1.0;
    let b = 2.0 * u.y - 1.0;
    if a == 0.0 && b == 0.0 {
        return vec2<f32>(0.0);
    }
    var r: f32;
    var phi: f32;
    if abs(a) > abs(b) {
        r = a;
        phi = (PI / 4.0) * (b / a);
    } else {
        r = b;
        phi = PI / 2.0 - (PI / 4.0) * (a / b);
    }
    return vec2<f32>(r * cos(phi), r * sin(phi));
}

fn cosine_hemisphere(u: vec2<f32>) -> vec3<f32> {
    let d = concentric_disk(u);
    let z = sqrt(max(1.0 - dot(d, d), 0.0));
    return vec3<f32>(d.x, d.y, z);
}

fn uniform_sphere(u: vec2<f32>) -> vec3<f32> {
    let z = 1.0 - 2.0 * u.x;
    let r = sqrt(max(1.0 - z * z, 0.0));
    let phi = 2.0 * PI * u.y;
    return vec3<f32>(r * cos(phi), r * sin(phi), z);
}

const UNIFORM_SPHERE_PDF: f32 = 0.0795774715459476678844;

// Barycentrics (b1, b2) of a uniform point on a triangle.
fn uniform_triangle(u: vec2<f32>) -> vec2<f32> {
    let su = sqrt(u.x);
    return vec2<f32>(u.y * su, 1.0 - su);
}

// Direction `v` given in the frame (t, b, n) around unit `n` (Duff et al. 2017), in world space.
// The frame of warp::Frame about unit normal n: (t, b, n) as the columns.
fn frame_of(n: vec3<f32>) -> mat3x3<f32> {
    var sign = 1.0;
    if n.z < 0.0 || (n.z == 0.0 && bitcast<u32>(n.z) != 0u) {
        sign = -1.0;
    }
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let t = vec3<f32>(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let bb = vec3<f32>(b, sign + n.y * n.y * a, -n.y);
    return mat3x3<f32>(t, bb, n);
}

fn frame_to_world(n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let f = frame_of(n);
    return f[0] * v.x + f[1] * v.y + f[2] * v.z;
}

fn power_heuristic(a: f32, b: f32) -> f32 {
    let a2 = a * a;
    let b2 = b * b;
    if a2 + b2 > 0.0 {
        return a2 / (a2 + b2);
    }
    return 0.0;
}

fn max_component(v: vec3<f32>) -> f32 {
    return max(max(v.x, v.y), v.z);
}
