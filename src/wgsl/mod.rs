//! What Rust and WGSL share, defined once on the Rust side: the structs (`structs::gpu_struct!`)
//! and the constants (`Constants`) that the shaders' prelude is generated from.

pub mod structs;

/// A WGSL constant's value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// `u32`.
    U32(u32),
    /// `f32`, written so that it parses to the same bits.
    F32(f32),
    /// `bool`.
    Bool(bool),
}

/// A table of named constants, written as WGSL `const` declarations in the order added.
#[derive(Clone, Debug, Default)]
pub struct Constants {
    entries: Vec<(&'static str, Value)>,
}

impl Constants {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a `u32` constant.
    pub fn u32(&mut self, name: &'static str, value: u32) -> &mut Self {
        self.push(name, Value::U32(value))
    }

    /// Adds an `f32` constant.
    pub fn f32(&mut self, name: &'static str, value: f32) -> &mut Self {
        self.push(name, Value::F32(value))
    }

    /// Adds a `bool` constant.
    pub fn bool(&mut self, name: &'static str, value: bool) -> &mut Self {
        self.push(name, Value::Bool(value))
    }

    fn push(&mut self, name: &'static str, value: Value) -> &mut Self {
        debug_assert!(
            self.entries.iter().all(|(n, _)| *n != name),
            "WGSL constant {name} defined twice"
        );
        self.entries.push((name, value));
        self
    }

    /// The value of `name`, where the table has it.
    pub fn get(&self, name: &str) -> Option<Value> {
        self.entries
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| *v)
    }

    /// The constants' names and values, in the order added.
    pub fn entries(&self) -> &[(&'static str, Value)] {
        &self.entries
    }

    /// `const NAME: TYPE = VALUE;` per line.
    pub fn wgsl(&self) -> String {
        let mut out = String::new();
        for (name, value) in &self.entries {
            let line = match value {
                Value::U32(v) => format!("const {name}: u32 = {v}u;\n"),
                // Debug prints the shortest decimal that reads back to the same f32.
                Value::F32(v) => format!("const {name}: f32 = {v:?};\n"),
                Value::Bool(v) => format!("const {name}: bool = {v};\n"),
            };
            out.push_str(&line);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constants_read_back_exactly() {
        let mut c = Constants::new();
        c.u32("A", 7)
            .f32("B", std::f32::consts::PI)
            .f32("C", 4294967296.0)
            .bool("D", true);
        let text = c.wgsl();
        assert!(text.contains("const A: u32 = 7u;\n"));
        assert!(text.contains("const D: bool = true;\n"));
        for line in text.lines().filter(|l| l.contains(": f32")) {
            let v: f32 = line
                .split("= ")
                .nth(1)
                .unwrap()
                .trim_end_matches(';')
                .parse()
                .unwrap();
            assert!(v == std::f32::consts::PI || v == 4294967296.0, "{line}");
        }
    }
}
