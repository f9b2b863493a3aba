// Constants of the wavefront: none are typed here any more. The structs shared with Rust (Params,
// Push, WideNode, BvhTriangle, Vertex, Material, Texture, Emitter, BdptVertex), the loaders of
// their table rows and every constant the shaders share with Rust (PI, FRAC_1_PI, the counter
// layout, STACK_SIZE, RR_DEPTH, NOT_EMISSIVE, MISS, the random-number groups of each vertex,
// the strategy kinds, the splat and texture formats and the SCENE_HAS_* features) are generated
// from their one definition in Rust into the prelude (src/wavefront/prelude.rs, layout.rs).
