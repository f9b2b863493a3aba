//! Branches on constants, taken out before the driver sees them.
//!
//! The shaders test the scene's features with `if SCENE_HAS_X` on `const` bools of the prelude,
//! and naga writes both sides into the SPIR-V. Drivers fold them too, but only after they have
//! inlined every call into both sides: lavapipe spends most of a cold start in those passes
//! (BENCHMARKS.md, "Branches on constants"). Here an `if` whose condition is a constant keeps
//! only the side it takes, and `naga::compact` then drops the functions nothing calls.

use naga::{Arena, Block, Expression, Handle, Literal, Module, Statement, UnaryOperator};

/// Replaces every `if` on a constant in `module`'s functions by the block it takes, then drops
/// what only the other blocks used. `module` stays valid: nothing but statements, what only
/// they used and the names of `let`s goes, and each taken block stays a block of its own (its
/// scope unchanged).
pub fn fold_constant_branches(module: &mut Module) {
    let Module {
        constants,
        global_expressions,
        functions,
        entry_points,
        ..
    } = module;
    let globals = Globals {
        constants,
        expressions: global_expressions,
    };
    let bodies = functions
        .iter_mut()
        .map(|(_, f)| f)
        .chain(entry_points.iter_mut().map(|e| &mut e.function));
    for f in bodies {
        let body = std::mem::take(&mut f.body);
        f.body = fold_block(body, &globals, &f.expressions);
        // `let` names keep their expressions through `compact`, those of the sides dropped
        // too, which the validator would then find in no statement. They only name SPIR-V
        // values for debuggers (naga writes them with `WriterFlags::DEBUG` alone).
        f.named_expressions.clear();
    }
    naga::compact::compact(module, naga::compact::KeepUnused::No);
}

/// The module-wide arenas a constant's value lives in.
struct Globals<'a> {
    constants: &'a Arena<naga::Constant>,
    expressions: &'a Arena<Expression>,
}

fn fold_block(block: Block, globals: &Globals, expressions: &Arena<Expression>) -> Block {
    let fold = |b: Block| fold_block(b, globals, expressions);
    let mut out = Block::with_capacity(block.len());
    for (statement, span) in block.span_into_iter() {
        let statement = match statement {
            Statement::If {
                condition,
                accept,
                reject,
            } => match known(condition, &out, globals, expressions) {
                Some(true) => Statement::Block(fold(accept)),
                Some(false) => Statement::Block(fold(reject)),
                None => Statement::If {
                    condition,
                    accept: fold(accept),
                    reject: fold(reject),
                },
            },
            Statement::Block(b) => Statement::Block(fold(b)),
            Statement::Loop {
                body,
                continuing,
                break_if,
            } => Statement::Loop {
                body: fold(body),
                continuing: fold(continuing),
                break_if,
            },
            Statement::Switch { selector, cases } => Statement::Switch {
                selector,
                cases: cases
                    .into_iter()
                    .map(|c| naga::SwitchCase {
                        body: fold(c.body),
                        ..c
                    })
                    .collect(),
            },
            other => other,
        };
        out.push(statement, span);
    }
    out
}

/// The value of boolean expression `e` where it is known before the driver runs: a literal,
/// a constant, their negation, or a load of a local that the statements just before it (`done`,
/// the block so far) set to one. The last is how naga writes `A && b` and `A || b`: `b` runs in
/// an `if` on `A` that stores into a local, and the `if` that follows loads it.
fn known(
    e: Handle<Expression>,
    done: &Block,
    globals: &Globals,
    expressions: &Arena<Expression>,
) -> Option<bool> {
    match expressions[e] {
        Expression::Literal(Literal::Bool(b)) => Some(b),
        Expression::Constant(c) => match globals.expressions[globals.constants[c].init] {
            Expression::Literal(Literal::Bool(b)) => Some(b),
            _ => None,
        },
        Expression::Unary {
            op: UnaryOperator::LogicalNot,
            expr,
        } => known(expr, done, globals, expressions).map(|b| !b),
        Expression::Load { pointer } => {
            let Expression::LocalVariable(local) = expressions[pointer] else {
                return None;
            };
            let value = last_store(done, local, e, expressions)?;
            known(value, &Block::new(), globals, expressions)
        }
        _ => None,
    }
}

/// The value stored into `local` by the last statement of `done` (or of the block it ends with)
/// that is not an `Emit`, where `load` is emitted after it.
fn last_store(
    done: &Block,
    local: Handle<naga::LocalVariable>,
    load: Handle<Expression>,
    expressions: &Arena<Expression>,
) -> Option<Handle<Expression>> {
    let mut load_emitted = false;
    for statement in done.iter().rev() {
        match statement {
            Statement::Emit(range) => load_emitted |= range.clone().any(|h| h == load),
            Statement::Store { pointer, value } if load_emitted => {
                let Expression::LocalVariable(l) = expressions[*pointer] else {
                    return None;
                };
                return (l == local).then_some(*value);
            }
            Statement::Block(inner) if load_emitted => {
                return stored_at_end(inner, local, expressions);
            }
            _ => return None,
        }
    }
    None
}

/// The value the last statement of `block` (or of the block it ends with) stores into `local`.
fn stored_at_end(
    block: &Block,
    local: Handle<naga::LocalVariable>,
    expressions: &Arena<Expression>,
) -> Option<Handle<Expression>> {
    match block.last()? {
        Statement::Store { pointer, value } => match expressions[*pointer] {
            Expression::LocalVariable(l) if l == local => Some(*value),
            _ => None,
        },
        Statement::Block(inner) => stored_at_end(inner, local, expressions),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::fold_constant_branches;

    /// The calls to `g` left in entry point `main` of `src` once folded, and whether `g` and
    /// `h` are still in the module.
    fn after_fold(src: &str) -> (usize, bool, bool) {
        let mut module = naga::front::wgsl::parse_str(src).unwrap();
        fold_constant_branches(&mut module);
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .expect("the folded module validates");
        let size = crate::gpu::shader::inlined_size(&module, &module.entry_points[0].function);
        let has = |name: &str| {
            module
                .functions
                .iter()
                .any(|(_, f)| f.name.as_deref() == Some(name))
        };
        (size, has("g"), has("h"))
    }

    const HEADER: &str = "const A: bool = true;\nconst B: bool = false;\n\
        fn g(x: f32) -> f32 { var y = x; for (var i = 0; i < 4; i++) { y = y * y + x; } return y; }\n\
        fn h(x: f32) -> f32 { return x + 1.0; }\n";

    fn with_main(body: &str) -> String {
        format!("{HEADER}@compute @workgroup_size(1) fn main() {{\n    var x = 1.0;\n{body}\n}}\n")
    }

    #[test]
    fn a_branch_on_a_constant_keeps_the_side_it_takes() {
        let (none, ..) = after_fold(&with_main("x = h(x);"));
        for body in [
            "if B { x = g(x); }\nx = h(x);",
            "if !A { x = g(x); } else { x = h(x); }",
            "if B && x > 0.0 { x = g(x); }\nx = h(x);",
            "if A && B { x = g(x); }\nx = h(x);",
            "if !(A || x > 0.0) { x = g(x); }\nx = h(x);",
        ] {
            let (size, has_g, has_h) = after_fold(&with_main(body));
            assert!(!has_g && has_h, "{body}: g {has_g}, h {has_h}");
            assert!(size <= none + 12, "{body}: {size} against {none}");
        }
    }

    #[test]
    fn a_branch_on_a_value_stays() {
        for body in [
            "if x > 0.0 { x = g(x); }",
            "if A && x > 0.0 { x = g(x); }",
            "if B || x > 0.0 { x = g(x); }",
            "var c = false;\nlet d = c;\nc = true;\nif d { x = g(x); }",
        ] {
            let (_, has_g, _) = after_fold(&with_main(body));
            assert!(has_g, "{body}: g was dropped");
        }
        // Taken sides keep their calls.
        let (_, has_g, _) = after_fold(&with_main("if A { x = g(x); }"));
        assert!(has_g);
    }
}
