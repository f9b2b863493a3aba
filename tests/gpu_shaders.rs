//! Every stage shader composes and validates (no device needed), and the structs shared with
//! WGSL have the same size on both sides.

use pathwave::gpu::shader::{self, Target};
use pathwave::wavefront::{layout::shared_structs, prelude, Films, SceneFeatures};

const TARGET: Target = Target {
    int64_atomics: true,
    zero_init_workgroup_memory: true,
};

#[test]
fn every_stage_composes_validates_and_compiles() {
    let out = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/shaders");
    std::fs::create_dir_all(&out).unwrap();
    // Both ways of sharing out the queues (for GPUs and for CPU devices), and both traversals
    // (our BVH and the device's ray queries).
    // The CPU queues with films split over several buffers (the AOVs' too): the generated
    // functions that find a pixel's buffer.
    let split = Films::new(3072, 777 * 56, None, true);
    assert_eq!((split.film.buffers(), split.aov.buffers()), (2, 4));
    for (cpu_queues, ray_query) in [(false, false), (true, false), (false, true)] {
        let films = if cpu_queues { split } else { Films::single(64) };
        for stage in shader::STAGES {
            let pre = prelude(21, SceneFeatures::ALL, cpu_queues, &films, ray_query);
            let src = shader::compose(stage, &pre).unwrap();
            let spv = shader::compile(stage, &src, TARGET, &[("WORKGROUP_SIZE", 64.0)])
                .unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(spv[0], 0x0723_0203, "{stage}: not SPIR-V");
            // The shade kernels of the wavefront schedule trace their rays themselves.
            if src.text.contains("override EXTEND") {
                let fused = [("WORKGROUP_SIZE", 64.0), ("EXTEND", 1.0)];
                shader::compile(stage, &src, TARGET, &fused).unwrap_or_else(|e| panic!("{e}"));
            }
            // bvh_order counts the traversal's iterations for the ray_order bench.
            if *stage == "bvh_order" {
                let counting = [("WORKGROUP_SIZE", 64.0), ("COUNT_ITERATIONS", 1.0)];
                shader::compile(stage, &src, TARGET, &counting).unwrap_or_else(|e| panic!("{e}"));
            }
            if !cpu_queues && !ray_query {
                std::fs::write(out.join(format!("{stage}.wgsl")), &src.text).unwrap();
                std::fs::write(out.join(format!("{stage}.spv")), bytemuck::cast_slice(&spv))
                    .unwrap();
            }
        }
    }
}

#[test]
fn every_feature_variant_compiles() {
    // A scene selects its kernels' SCENE_HAS_* constants: every combination of the first four,
    // each with the materials' three (transmission only with glossy) in turn, both queue modes,
    // every stage, the fused shade too, must validate and compile to SPIR-V.
    for bits in 0..16u32 {
        let features = SceneFeatures {
            textures: bits & 1 != 0,
            environment: bits & 2 != 0,
            environment_map: bits & 2 != 0 && bits % 3 != 1,
            punctual: bits % 4 != 1,
            area_emitters: bits & 4 != 0,
            vertex_colors: bits & 8 != 0,
            glossy: bits % 3 != 0,
            transmission: bits % 3 == 2,
            emissive_textures: (bits ^ (bits >> 2)) & 1 != 0,
            normal_maps: (bits ^ (bits >> 1)) & 1 != 0,
            uv1: (bits ^ (bits >> 3)) & 1 != 0,
            alpha: bits % 5 < 2,
            volumes: bits % 7 < 3,
            extensions: bits % 5 >= 3,
            texel_images: 1 + bits % 4,
        };
        for cpu_queues in [false, true] {
            // Ray queries with the CPU queues too: on lavapipe both are there.
            let ray_query = bits % 2 == 1;
            let pre = prelude(7, features, cpu_queues, &Films::single(64), ray_query);
            for stage in shader::STAGES {
                let src = shader::compose(stage, &pre).unwrap();
                let mut constants = vec![("WORKGROUP_SIZE", 64.0)];
                if src.text.contains("override EXTEND") {
                    constants.push(("EXTEND", 1.0));
                }
                shader::compile(stage, &src, TARGET, &constants).unwrap_or_else(|e| {
                    panic!("{features:?}, cpu queues {cpu_queues}, ray query {ray_query}: {e}")
                });
            }
        }
    }
}

#[test]
fn shared_structs_match_naga_layout() {
    // The WGSL is generated from the Rust definitions; this holds WGSL's layout rules (vec3
    // alignment, padding) to Rust's repr(C), field by field.
    let src = shader::compose(
        "shade",
        &prelude(21, SceneFeatures::ALL, false, &Films::single(64), false),
    )
    .unwrap();
    let (module, _) = shader::validate("shade", &src, TARGET).unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let structs = shared_structs();
    assert_eq!(structs.len(), 11, "every shared struct is listed");
    for (name, rust_size, fields) in structs {
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("WGSL has no struct {name}"));
        let wgsl_size = layouter[handle].size as usize;
        assert_eq!(
            wgsl_size, rust_size,
            "{name}: WGSL {wgsl_size} bytes, Rust {rust_size}"
        );
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("{name} is not a struct in WGSL");
        };
        let wgsl: Vec<(String, usize)> = members
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
            .collect();
        let rust: Vec<(String, usize)> = fields
            .iter()
            .map(|f| (f.name.to_string(), f.offset))
            .collect();
        assert_eq!(wgsl, rust, "{name}: fields (name, offset) differ");
    }
}

#[test]
fn no_shader_types_a_shared_struct_or_constant_itself() {
    // The structs, their row loaders and the constants shared with Rust come from the prelude;
    // a shader file that declared one again would shadow the generated one or fail to compose.
    for (file, text) in shader::FILES {
        for (name, _, _) in shared_structs() {
            assert!(
                !text.contains(&format!("struct {name} {{")),
                "{file} declares struct {name}"
            );
        }
        for generated in [
            "fn load_wide_node",
            "fn load_triangle",
            "fn load_vertex",
            "fn vertex_position",
            "fn load_surface_material",
            "fn load_texture",
            "fn load_emitter",
            "const NOT_EMISSIVE",
            "const MISS",
            "const STRATEGY_SLOT_BITS",
            "const SPLAT_FRACTION",
            "const WRAP_",
            "const PI",
            "const RR_DEPTH",
            "const STRATEGY_KINDS",
            "fn path_dim_",
            "fn light_dim_",
        ] {
            assert!(!text.contains(generated), "{file} has its own {generated}");
        }
    }
}

#[test]
fn shader_errors_name_the_file_and_line() {
    let src = shader::Composed {
        text: "fn broken() -> u32 { return 1.5; }\n".into(),
        origin: vec![("shade.wgsl".into(), 42)],
    };
    let err = shader::validate("shade", &src, TARGET)
        .unwrap_err()
        .to_string();
    assert!(err.contains("shaders/shade.wgsl:42"), "{err}");
}
