// Structs shared with Rust (src/wavefront/layout.rs declares the same, and a test checks that
// naga's sizes equal Rust's). Constants of the wavefront.

// Per-dispatch constants (16 bytes of push constants).
struct Push {
    // Sample index (generate, shade), or which counter (dispatch_setup).
    a: u32,
    // Bounce index (extend, shade, connect), or which dispatch entry (dispatch_setup).
    b: u32,
    // First pixel of the tile.
    first_pixel: u32,
    // Paths in the tile.
    count: u32,
}

struct Params {
    // xyz: camera position; w: tan(yfov / 2).
    cam_position: vec4<f32>,
    // xyz: camera right; w: tan(yfov / 2) × aspect.
    cam_right: vec4<f32>,
    cam_up: vec4<f32>,
    cam_forward: vec4<f32>,
    // rgb: environment radiance; w: probability of choosing the environment.
    env_radiance: vec4<f32>,
    width: u32,
    height: u32,
    max_depth: u32,
    seed: u32,
    // Area emitters (the environment, when present, is entry `emitter_count` of the cdf).
    emitter_count: u32,
    has_environment: u32,
    // Ray offset from surfaces, scaled to the scene.
    epsilon: f32,
    // Path slots per tile (the stride of bdpt's vertex buffer).
    paths_in_flight: u32,
    // xyz: centre of the scene's bounding sphere; w: its radius (light paths from the environment).
    scene_sphere: vec4<f32>,
}

// A node of the GPU's 4-wide BVH (GpuWideNode in src/wavefront/layout.rs): one bound of all four
// children's boxes per vector, and their references: a wide node's index, LEAF_BIT | first
// triangle << 4 | triangle count, or EMPTY_CHILD.
struct WideNode {
    min_x: vec4<f32>,
    min_y: vec4<f32>,
    min_z: vec4<f32>,
    max_x: vec4<f32>,
    max_y: vec4<f32>,
    max_z: vec4<f32>,
    children: vec4<u32>,
}

struct BvhTriangle {
    v0: vec3<f32>,
    scene_index: u32,
    e1: vec3<f32>,
    _pad0: u32,
    e2: vec3<f32>,
    _pad1: u32,
}

struct Vertex {
    // xyz: position; w: texture u.
    position: vec4<f32>,
    // xyz: shading normal; w: texture v.
    normal: vec4<f32>,
    // rgb: vertex colour.
    color: vec4<f32>,
}

struct Material {
    // rgb: Lambertian albedo factor.
    base_color: vec4<f32>,
    // rgb: emitted radiance.
    emission: vec4<f32>,
    // Index into `textures`, or -1.
    texture: i32,
    double_sided: u32,
    _pad0: u32,
    _pad1: u32,
}

struct Texture {
    width: u32,
    height: u32,
    // First texel in `texels`.
    offset: u32,
    // wrap_s | wrap_t << 8; 0 repeat, 1 mirrored repeat, 2 clamp to edge.
    wrap: u32,
}

struct Emitter {
    triangle: u32,
    two_sided: u32,
    area: f32,
    // Probability of choosing this emitter.
    pdf_select: f32,
    radiance: vec4<f32>,
}

// A bdpt subpath vertex (src/reference/bdpt.rs `Vertex`).
struct BdptVertex {
    // xyz: position, or the unit direction towards the environment; w: kind (bits, KIND_*).
    position: vec4<f32>,
    // xyz: geometric normal on the side the subpath arrived from; w: pdf_fwd.
    ng: vec4<f32>,
    // xyz: shading normal; w: pdf_rev.
    ns: vec4<f32>,
    // rgb: throughput up to and including this vertex (1 / p for y0).
    beta: vec4<f32>,
    // rgb: albedo; w: area emitter index (bits), or NOT_EMISSIVE.
    albedo: vec4<f32>,
}

const NOT_EMISSIVE: u32 = 0xffffffffu;
const MISS: u32 = 0xffffffffu;
// MAX_BOUNCES, SHADOW_COUNTERS and INVALID_COUNTER (the counter layout), STACK_SIZE, RR_DEPTH,
// LIGHT_BASE (bdpt's light-subpath random numbers) and the SCENE_HAS_* features come with the
// generated prelude (src/wavefront/mod.rs).
const PI: f32 = 3.14159265358979323846;
const FRAC_1_PI: f32 = 0.318309886183790671538;
