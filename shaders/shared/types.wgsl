// Constants of the wavefront. The structs shared with Rust (Params, Push, WideNode, BvhTriangle,
// Vertex, Material, Texture, Emitter, BdptVertex) and the loaders of their table rows are
// generated from their one definition in Rust (src/wavefront/layout.rs) into the prelude.

// The counter layout, STACK_SIZE, RR_DEPTH, NOT_EMISSIVE, MISS, the random-number dimensions of each
// vertex and the SCENE_HAS_* features come with the generated prelude (src/wavefront/mod.rs).
const PI: f32 = 3.14159265358979323846;
const FRAC_1_PI: f32 = 0.318309886183790671538;
