//! Every stage shader composes and validates (no device needed), and the structs shared with
//! WGSL have the same size on both sides.

use pathwave::gpu::shader::{self, Target};
use pathwave::wavefront::{layout::shared_struct_sizes, prelude, SceneFeatures};

const TARGET: Target = Target {
    int64_atomics: true,
    zero_init_workgroup_memory: true,
};

#[test]
fn every_stage_composes_validates_and_compiles() {
    let out = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/shaders");
    std::fs::create_dir_all(&out).unwrap();
    // Both ways of sharing out the queues: for GPUs and for CPU devices.
    for cpu_queues in [false, true] {
        for stage in shader::STAGES {
            let pre = prelude(21, SceneFeatures::ALL, cpu_queues);
            let src = shader::compose(stage, &pre).unwrap();
            let spv = shader::compile(stage, &src, TARGET, &[("WORKGROUP_SIZE", 64.0)])
                .unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(spv[0], 0x0723_0203, "{stage}: not SPIR-V");
            // The shade kernels of the wavefront schedule trace their rays themselves.
            if src.text.contains("override EXTEND") {
                let fused = [("WORKGROUP_SIZE", 64.0), ("EXTEND", 1.0)];
                shader::compile(stage, &src, TARGET, &fused).unwrap_or_else(|e| panic!("{e}"));
            }
            if !cpu_queues {
                std::fs::write(out.join(format!("{stage}.wgsl")), &src.text).unwrap();
                std::fs::write(out.join(format!("{stage}.spv")), bytemuck::cast_slice(&spv))
                    .unwrap();
            }
        }
    }
}

#[test]
fn shared_structs_match_naga_layout() {
    let src = shader::compose("shade", &prelude(21, SceneFeatures::ALL, false)).unwrap();
    let (module, _) = shader::validate("shade", &src, TARGET).unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    for (name, rust_size) in shared_struct_sizes() {
        let (handle, _) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("WGSL has no struct {name}"));
        let wgsl_size = layouter[handle].size as usize;
        assert_eq!(
            wgsl_size, rust_size,
            "{name}: WGSL {wgsl_size} bytes, Rust {rust_size}"
        );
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
