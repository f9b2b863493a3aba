//! WGSL composition and compilation: `#import name` pastes `shaders/shared/name.wgsl` once;
//! `#if FLAG` … `#else` … `#endif` keeps the lines that the prelude's `bool` constant FLAG picks
//! (`#if !FLAG` the others). naga validates the result and applies `override` constants (naga
//! emits no specialization constants, so its pipeline-constants pass is the only place to set
//! them); then branches on constants are folded (`fold`) and SPIR-V 1.3 is written.
//!
//! The shader files are compiled into the binary, so `pathwave` runs from any folder.

use super::fold;
use crate::{Error, Result};
use std::collections::{HashMap, HashSet};

/// (path under `shaders/`, text) of one shader file.
macro_rules! shader_file {
    ($path:literal) => {
        ($path, include_str!(concat!("../../shaders/", $path)))
    };
}

/// Every file under `shaders/`, by its path relative to that folder (the test-only stages
/// with the `testkit` feature alone).
pub const FILES: &[(&str, &str)] = &[
    shader_file!("generate.wgsl"),
    shader_file!("extend.wgsl"),
    shader_file!("shade.wgsl"),
    shader_file!("connect.wgsl"),
    shader_file!("accumulate.wgsl"),
    shader_file!("dispatch_setup.wgsl"),
    shader_file!("light_generate.wgsl"),
    shader_file!("light_shade.wgsl"),
    shader_file!("light_connect.wgsl"),
    shader_file!("megakernel.wgsl"),
    shader_file!("light_megakernel.wgsl"),
    shader_file!("bdpt_generate.wgsl"),
    shader_file!("bdpt_shade.wgsl"),
    shader_file!("bdpt_connect_s0.wgsl"),
    shader_file!("bdpt_connect_t1.wgsl"),
    shader_file!("bdpt_connect_s1.wgsl"),
    shader_file!("bdpt_connect_st.wgsl"),
    shader_file!("bdpt_enqueue.wgsl"),
    shader_file!("merge_store.wgsl"),
    shader_file!("merge_grid_count.wgsl"),
    shader_file!("merge_grid_scan.wgsl"),
    shader_file!("merge_grid_scatter.wgsl"),
    shader_file!("merge_gather.wgsl"),
    #[cfg(feature = "testkit")]
    shader_file!("bvh_test.wgsl"),
    #[cfg(feature = "testkit")]
    shader_file!("bvh_order.wgsl"),
    #[cfg(feature = "testkit")]
    shader_file!("probe.wgsl"),
    shader_file!("aov.wgsl"),
    shader_file!("shared/types.wgsl"),
    shader_file!("shared/tables.wgsl"),
    shader_file!("shared/queue.wgsl"),
    shader_file!("shared/queue_cpu.wgsl"),
    shader_file!("shared/queue_gpu.wgsl"),
    shader_file!("shared/rng.wgsl"),
    shader_file!("shared/sobol.wgsl"),
    shader_file!("shared/sampler.wgsl"),
    shader_file!("shared/bvh.wgsl"),
    shader_file!("shared/traverse_bvh.wgsl"),
    shader_file!("shared/traverse_ray_query.wgsl"),
    shader_file!("shared/camera.wgsl"),
    shader_file!("shared/surface.wgsl"),
    shader_file!("shared/bsdf.wgsl"),
    shader_file!("shared/layers.wgsl"),
    shader_file!("shared/emitter.wgsl"),
    shader_file!("shared/environment.wgsl"),
    shader_file!("shared/warp.wgsl"),
    shader_file!("shared/film.wgsl"),
    shader_file!("shared/tile.wgsl"),
    shader_file!("shared/splat.wgsl"),
    shader_file!("shared/path.wgsl"),
    shader_file!("shared/light_path.wgsl"),
    shader_file!("shared/bdpt.wgsl"),
    shader_file!("shared/strategy.wgsl"),
    shader_file!("shared/merge.wgsl"),
];

/// The stage shaders (one entry point each, named like the file); those only tests and benches
/// run are there with the `testkit` feature alone.
pub const STAGES: &[&str] = &[
    "generate",
    "extend",
    "shade",
    "connect",
    "accumulate",
    "dispatch_setup",
    "light_generate",
    "light_shade",
    "light_connect",
    "megakernel",
    "light_megakernel",
    "bdpt_generate",
    "bdpt_shade",
    "bdpt_connect_s0",
    "bdpt_connect_t1",
    "bdpt_connect_s1",
    "bdpt_connect_st",
    "bdpt_enqueue",
    "merge_store",
    "merge_grid_count",
    "merge_grid_scan",
    "merge_grid_scatter",
    "merge_gather",
    #[cfg(feature = "testkit")]
    "bvh_test",
    #[cfg(feature = "testkit")]
    "bvh_order",
    #[cfg(feature = "testkit")]
    "probe",
];

fn file(name: &str) -> Option<&'static str> {
    FILES.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Composed WGSL and, for each of its lines, the file and line it came from.
pub struct Composed {
    /// The composed WGSL source.
    pub text: String,
    /// For line i + 1 of `text`, its file (under shaders/, or "`<generated bindings>`") and
    /// line.
    pub origin: Vec<(String, usize)>,
}

impl Composed {
    fn where_is(&self, line: usize) -> String {
        match self.origin.get(line.wrapping_sub(1)) {
            Some((f, l)) => format!("shaders/{f}:{l}"),
            None => format!("composed line {line}"),
        }
    }
}

/// Composes stage `name` (e.g. "extend") after `prelude` (generated declarations, whose
/// `#import` lines pick shared files too, such as how queues are shared out on this kind of device).
pub fn compose(name: &str, prelude: &str) -> Result<Composed> {
    let mut out = Composed {
        text: String::new(),
        origin: Vec::new(),
    };
    let mut ctx = Context {
        seen: HashSet::new(),
        flags: flags(prelude),
    };
    let mut imports = Vec::new();
    for (i, line) in prelude.lines().enumerate() {
        if let Some(rest) = line.trim().strip_prefix("#import") {
            imports.push(format!("shared/{}.wgsl", rest.trim()));
            continue;
        }
        out.text.push_str(line);
        out.text.push('\n');
        out.origin.push(("<generated bindings>".into(), i + 1));
    }
    // The shared structs come first: the generated bindings use them.
    for path in [
        "shared/types.wgsl",
        "shared/tables.wgsl",
        "shared/queue.wgsl",
    ] {
        paste(path, &mut out, &mut ctx)?;
    }
    for dep in imports {
        paste(&dep, &mut out, &mut ctx)?;
    }
    paste(&format!("{name}.wgsl"), &mut out, &mut ctx)?;
    Ok(out)
}

/// What composing one stage keeps track of.
struct Context {
    /// The files pasted so far.
    seen: HashSet<String>,
    /// The prelude's `bool` constants, which `#if` reads.
    flags: HashMap<String, bool>,
}

/// The `bool` constants of `prelude`, in the form `wgsl::Constants` writes them
/// (`const NAME: bool = true;`).
fn flags(prelude: &str) -> HashMap<String, bool> {
    prelude
        .lines()
        .filter_map(|line| {
            let rest = line.trim().strip_prefix("const ")?;
            let (name, value) = rest.split_once(": bool = ")?;
            let value = value.trim().strip_suffix(';')?;
            Some((name.trim().to_string(), value == "true"))
        })
        .collect()
}

/// An open `#if`: whether its lines are kept, whether its `#else` came, and its line.
struct Section {
    keep: bool,
    in_else: bool,
    line: usize,
}

fn paste(path: &str, out: &mut Composed, ctx: &mut Context) -> Result<()> {
    if !ctx.seen.insert(path.to_string()) {
        return Ok(());
    }
    let text = file(path).ok_or_else(|| Error::Shader {
        file: path.into(),
        message: "no such shader file".into(),
    })?;
    for (n, line) in kept_lines(path, text, &ctx.flags)? {
        if let Some(rest) = line.trim().strip_prefix("#import") {
            let dep = format!("shared/{}.wgsl", rest.trim());
            if file(&dep).is_none() {
                return Err(Error::Shader {
                    file: format!("{path}:{n}"),
                    message: format!("#import of unknown file shaders/{dep}"),
                });
            }
            paste(&dep, out, ctx)?;
        } else {
            out.text.push_str(line);
            out.text.push('\n');
            out.origin.push((path.to_string(), n));
        }
    }
    Ok(())
}

/// The lines of `text` (file `path`) that its `#if` sections keep under `flags`, with their
/// line numbers; the directives themselves go.
fn kept_lines<'a>(
    path: &str,
    text: &'a str,
    flags: &HashMap<String, bool>,
) -> Result<Vec<(usize, &'a str)>> {
    let fail = |line: usize, message: String| Error::Shader {
        file: format!("{path}:{line}"),
        message,
    };
    let mut open: Vec<Section> = Vec::new();
    let mut kept = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let directive = line.trim();
        if let Some(rest) = directive.strip_prefix("#if ") {
            let rest = rest.trim();
            let (negated, flag) = match rest.strip_prefix('!') {
                Some(flag) => (true, flag.trim()),
                None => (false, rest),
            };
            let value = *flags.get(flag).ok_or_else(|| {
                fail(
                    i + 1,
                    format!("#if of {flag}, which the prelude does not define as a bool"),
                )
            })?;
            open.push(Section {
                keep: value != negated,
                in_else: false,
                line: i + 1,
            });
        } else if directive == "#else" {
            match open.last_mut() {
                Some(s) if !s.in_else => {
                    s.keep = !s.keep;
                    s.in_else = true;
                }
                _ => return Err(fail(i + 1, "#else without its #if".into())),
            }
        } else if directive == "#endif" {
            if open.pop().is_none() {
                return Err(fail(i + 1, "#endif without its #if".into()));
            }
        } else if open.iter().all(|s| s.keep) {
            kept.push((i + 1, line));
        }
    }
    match open.last() {
        Some(s) => Err(fail(s.line, "#if without its #endif".into())),
        None => Ok(kept),
    }
}

/// Options that depend on the device.
#[derive(Clone, Copy, Debug)]
pub struct Target {
    /// The device's 64-bit storage-buffer atomics are enabled: naga accepts 64-bit integers
    /// and their atomics.
    pub int64_atomics: bool,
    /// The device zero-initialises workgroup memory itself; otherwise naga's SPIR-V does.
    pub zero_init_workgroup_memory: bool,
}

/// Validated naga module of one composed stage.
pub fn validate(
    name: &str,
    src: &Composed,
    target: Target,
) -> Result<(naga::Module, naga::valid::ModuleInfo)> {
    // Errors name the shader file and line the composed line came from.
    let fail = |at: Option<naga::SourceLocation>, message: String| Error::Shader {
        file: format!("{name}.wgsl"),
        message: format!(
            "{}: {message}",
            at.map(|l| src.where_is(l.line_number as usize))
                .unwrap_or_default()
        ),
    };
    let module = naga::front::wgsl::parse_str(&src.text)
        .map_err(|e| fail(e.location(&src.text), e.emit_to_string(&src.text)))?;
    let info = validator(target)
        .validate(&module)
        .map_err(|e| fail(e.location(&src.text), e.emit_to_string(&src.text)))?;
    Ok((module, info))
}

/// naga's validator for `target`.
fn validator(target: Target) -> naga::valid::Validator {
    use naga::valid::Capabilities as C;
    // Subgroup operations appear only where the device has them (queue appends on lavapipe,
    // see wavefront::prelude), so naga may always accept them.
    // Ray queries likewise appear only where the device has them (`--traversal ray-query`).
    let mut caps = C::IMMEDIATES | C::SUBGROUP | C::RAY_QUERY;
    if target.int64_atomics {
        caps |= C::SHADER_INT64 | C::SHADER_INT64_ATOMIC_ALL_OPS;
    }
    let mut v = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps);
    v.subgroup_stages(naga::valid::ShaderStages::COMPUTE)
        .subgroup_operations(naga::valid::SubgroupOperationSet::all());
    v
}

/// SPIR-V of entry point `name`, with `overrides` applied and then its branches on constants
/// folded (`fold`).
pub fn compile(
    name: &str,
    src: &Composed,
    target: Target,
    overrides: &[(&str, f64)],
) -> Result<Vec<u32>> {
    compile_with_cost(name, src, target, overrides).map(|(spv, _)| spv)
}

/// `compile`, with the size of entry point `name` once the driver inlines every call
/// (`inlined_size`).
pub fn compile_with_cost(
    name: &str,
    src: &Composed,
    target: Target,
    overrides: &[(&str, f64)],
) -> Result<(Vec<u32>, usize)> {
    let (module, info) = validate(name, src, target)?;
    let mut constants = naga::back::PipelineConstants::default();
    for (k, v) in overrides {
        constants.insert((*k).to_string(), *v);
    }
    let fail = |m: String| Error::Shader {
        file: format!("{name}.wgsl"),
        message: m,
    };
    let (module, _) = naga::back::pipeline_constants::process_overrides(
        &module,
        &info,
        Some((naga::ShaderStage::Compute, name)),
        &constants,
    )
    .map_err(|e| fail(format!("overrides: {e}")))?;
    // After the overrides, which are constants by then, so that branches on them fold too.
    let mut module = module.into_owned();
    module.entry_points.retain(|e| e.name == name);
    fold::fold_constant_branches(&mut module);
    let info = validator(target).validate(&module).map_err(|e| {
        fail(format!(
            "after folding constant branches: {}",
            e.emit_to_string(&src.text)
        ))
    })?;
    let options = naga::back::spv::Options {
        lang_version: (1, 3),
        flags: naga::back::spv::WriterFlags::empty(),
        zero_initialize_workgroup_memory: if target.zero_init_workgroup_memory {
            naga::back::spv::ZeroInitializeWorkgroupMemoryMode::Native
        } else {
            naga::back::spv::ZeroInitializeWorkgroupMemoryMode::Polyfill
        },
        // Loops here are bounded by construction (stack depth, path depth); naga's guard
        // counters would only cost time.
        force_loop_bounding: false,
        ..Default::default()
    };
    let pipeline = naga::back::spv::PipelineOptions {
        shader_stage: naga::ShaderStage::Compute,
        entry_point: name.to_string(),
    };
    let cost = module
        .entry_points
        .iter()
        .find(|e| e.name == name)
        .map_or(0, |e| inlined_size(&module, &e.function));
    let spv = naga::back::spv::write_vec(&module, &info, &options, Some(&pipeline))
        .map_err(|e| fail(format!("SPIR-V output: {e}")))?;
    Ok((spv, cost))
}

/// Expressions and statements of `f` with every call counted as the callee's body: what the
/// driver compiles after it inlines them (lavapipe does, before LLVM). LLVM's time follows it
/// better than the SPIR-V's size, which holds a function called five times once.
pub fn inlined_size(module: &naga::Module, f: &naga::Function) -> usize {
    fn function(
        module: &naga::Module,
        f: &naga::Function,
        sizes: &mut std::collections::HashMap<naga::Handle<naga::Function>, usize>,
    ) -> usize {
        f.expressions.len() + block(module, &f.body, sizes)
    }
    fn block(
        module: &naga::Module,
        b: &naga::Block,
        sizes: &mut std::collections::HashMap<naga::Handle<naga::Function>, usize>,
    ) -> usize {
        use naga::Statement as S;
        b.iter()
            .map(|s| {
                1 + match s {
                    S::Block(b) => block(module, b, sizes),
                    S::If { accept, reject, .. } => {
                        block(module, accept, sizes) + block(module, reject, sizes)
                    }
                    S::Switch { cases, .. } => {
                        cases.iter().map(|c| block(module, &c.body, sizes)).sum()
                    }
                    S::Loop {
                        body, continuing, ..
                    } => block(module, body, sizes) + block(module, continuing, sizes),
                    S::Call { function: h, .. } => match sizes.get(h) {
                        Some(&n) => n,
                        None => {
                            let n = function(module, &module.functions[*h], sizes);
                            sizes.insert(*h, n);
                            n
                        }
                    },
                    _ => 0,
                }
            })
            .sum()
    }
    function(module, f, &mut std::collections::HashMap::new())
}

#[cfg(test)]
mod tests {
    use super::{flags, inlined_size, kept_lines};

    /// The lines `text` keeps under the prelude `prelude`, or the error's message.
    fn kept(prelude: &str, text: &str) -> Result<Vec<String>, String> {
        kept_lines("t.wgsl", text, &flags(prelude))
            .map(|lines| lines.into_iter().map(|(n, l)| format!("{n}:{l}")).collect())
            .map_err(|e| e.to_string())
    }

    #[test]
    fn the_flags_are_the_bools_constants_writes() {
        let mut c = crate::wgsl::Constants::new();
        c.bool("A", true).bool("B", false).u32("C", 1).f32("D", 0.5);
        let f = flags(&c.wgsl());
        assert_eq!(f.len(), 2, "{f:?}");
        assert_eq!((f["A"], f["B"]), (true, false));
    }

    #[test]
    fn if_sections_keep_what_the_flags_pick() {
        let prelude = "const A: bool = true;\nconst B: bool = false;\nconst C: u32 = 1u;\n";
        let text =
            "a\n#if A\nb\n#if B\nc\n#else\nd\n#endif\n#else\ne\n#endif\n#if !B\nf\n#endif\ng";
        assert_eq!(
            kept(prelude, text).unwrap(),
            ["1:a", "3:b", "7:d", "13:f", "15:g"]
        );
        let nested_off = "#if B\n#if A\nx\n#else\ny\n#endif\n#endif\nz";
        assert_eq!(kept(prelude, nested_off).unwrap(), ["8:z"]);
    }

    #[test]
    fn if_sections_that_do_not_close_or_name_no_flag_are_errors() {
        let prelude = "const A: bool = true;\nconst C: u32 = 1u;\n";
        for (text, what) in [
            ("#if A\nx", "t.wgsl:1: #if without its #endif"),
            ("x\n#endif", "t.wgsl:2: #endif without its #if"),
            ("#else", "t.wgsl:1: #else without its #if"),
            (
                "#if A\n#else\n#else\n#endif",
                "t.wgsl:3: #else without its #if",
            ),
            ("#if C\n#endif", "t.wgsl:1: #if of C, which the prelude"),
            ("#if D\n#endif", "t.wgsl:1: #if of D, which the prelude"),
        ] {
            let e = kept(prelude, text).unwrap_err();
            assert!(e.contains(what), "{text:?}: {e}");
        }
    }

    /// The entry point's inlined size with `calls` calls of a function, and the function's.
    fn sizes_with_calls(calls: usize) -> (usize, usize) {
        let body = "    x = f(x);\n".repeat(calls);
        let src = format!(
            "fn f(a: f32) -> f32 {{ var b = a * 2.0 + 1.0; b = b * b - a; return sqrt(b); }}\n\
             @compute @workgroup_size(1) fn main() {{\n    var x = 1.0;\n{body}}}\n"
        );
        let module = naga::front::wgsl::parse_str(&src).unwrap();
        let f = module.functions.iter().next().unwrap().1;
        let main = &module.entry_points[0].function;
        (inlined_size(&module, main), inlined_size(&module, f))
    }

    #[test]
    fn every_call_counts_the_callee_again() {
        let (none, f) = sizes_with_calls(0);
        let (one, _) = sizes_with_calls(1);
        let (three, _) = sizes_with_calls(3);
        assert!(f > 5, "the callee's size: {f}");
        assert!(one - none >= f, "one call: {none} -> {one}, callee {f}");
        assert!(
            three - none >= 3 * f,
            "three calls: {none} -> {three}, callee {f}"
        );
    }
}
