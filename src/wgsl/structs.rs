//! Structs shared with WGSL, defined once in Rust: `gpu_struct!` declares the `#[repr(C)]` struct
//! and records each field's name, WGSL type, byte offset and doc comment, from which the WGSL
//! declaration, the loaders of table rows (src/gpu/table.rs) and, for path state kept in a
//! table, its storers are generated. The layout test
//! (tests/gpu_shaders.rs) holds every field's offset against naga's layout of the generated WGSL.

/// A Rust field type and the WGSL type with the same bytes.
pub trait WgslType {
    /// The WGSL type, as written in a declaration (e.g. "`vec3<f32>`").
    const WGSL: &'static str;
}

macro_rules! wgsl_type {
    ($($rust:ty => $wgsl:literal),* $(,)?) => {
        $(impl WgslType for $rust { const WGSL: &'static str = $wgsl; })*
    };
}
wgsl_type!(
    u32 => "u32",
    i32 => "i32",
    f32 => "f32",
    [f32; 3] => "vec3<f32>",
    [f32; 4] => "vec4<f32>",
    [u32; 4] => "vec4<u32>",
    [i32; 4] => "vec4<i32>",
);

/// One field of a shared struct.
#[derive(Clone, Copy, Debug)]
pub struct Field {
    /// The field's name, the same in Rust and WGSL.
    pub name: &'static str,
    /// Its WGSL type (`WgslType::WGSL`).
    pub wgsl_type: &'static str,
    /// Its byte offset in the struct (`offset_of!`).
    pub offset: usize,
    /// Its doc comment, lines joined by '\n' (becomes the WGSL comment).
    pub doc: &'static str,
}

/// A struct with the same layout in Rust and WGSL.
pub trait GpuStruct: Sized {
    /// The struct's name in WGSL.
    const WGSL_NAME: &'static str;
    /// Its doc comment, each line followed by '\n' (becomes the WGSL comment).
    const DOC: &'static str;
    /// Its fields, in declaration order.
    fn fields() -> Vec<Field>;
    /// Its size in bytes (Rust's, which the layout test holds against WGSL's).
    fn size() -> usize {
        std::mem::size_of::<Self>()
    }
}

/// Declares a `#[repr(C)]` Pod struct shared with WGSL under the name given first, with
/// `GpuStruct` for it. Field types must be `WgslType`s.
macro_rules! gpu_struct {
    (
        $(#[doc = $sdoc:literal])*
        $wgsl:literal pub struct $name:ident {
            $( $(#[doc = $doc:literal])* pub $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[doc = $sdoc])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name {
            $( $(#[doc = $doc])* pub $field: $ty ),*
        }

        impl $crate::wgsl::structs::GpuStruct for $name {
            const WGSL_NAME: &'static str = $wgsl;
            const DOC: &'static str = concat!($($sdoc, "\n",)* "");
            fn fields() -> Vec<$crate::wgsl::structs::Field> {
                vec![$($crate::wgsl::structs::Field {
                    name: stringify!($field),
                    wgsl_type: <$ty as $crate::wgsl::structs::WgslType>::WGSL,
                    offset: std::mem::offset_of!($name, $field),
                    doc: concat!($($doc, "\n",)* ""),
                }),*]
            }
        }
    };
}
pub(crate) use gpu_struct;

fn comment(doc: &str, indent: &str) -> String {
    doc.lines()
        .map(|l| format!("{indent}//{}\n", l.trim_end()))
        .collect()
}

/// The WGSL declaration of `T`, with its doc comments.
pub fn declaration<T: GpuStruct>() -> String {
    let mut s = comment(T::DOC, "");
    s += &format!("struct {} {{\n", T::WGSL_NAME);
    for f in T::fields() {
        s += &comment(f.doc, "    ");
        s += &format!("    {}: {},\n", f.name, f.wgsl_type);
    }
    s + "}\n"
}

/// How a loader reads one field of its struct.
#[derive(Clone, Copy, Debug)]
pub enum Read {
    /// Not read: the field is the zero value of its type (rows that no field reads are never
    /// loaded: on lavapipe each costs a fetch call).
    Skip(&'static str),
    /// Read only when the WGSL constant is true, otherwise the expression given.
    When {
        /// The field's name.
        field: &'static str,
        /// The WGSL `bool` constant that says whether to read it.
        constant: &'static str,
        /// The WGSL expression the field takes where the constant is false.
        otherwise: &'static str,
    },
}

/// The expression that takes a field of type `ty` out of the 16-byte row `row` at 4-byte lane
/// `lane`.
fn extract(row: &str, lane: usize, ty: &str) -> String {
    let c = ["x", "y", "z", "w"][lane];
    match ty {
        "vec4<f32>" => format!("bitcast<vec4<f32>>({row})"),
        "vec4<u32>" => row.to_string(),
        "vec4<i32>" => format!("bitcast<vec4<i32>>({row})"),
        "vec3<f32>" => format!("bitcast<vec3<f32>>({row}.xyz)"),
        "u32" => format!("{row}.{c}"),
        "i32" | "f32" => format!("bitcast<{ty}>({row}.{c})"),
        other => panic!("no row reader for {other}"),
    }
}

fn rows_of<T: GpuStruct>() -> usize {
    assert!(
        T::size().is_multiple_of(16),
        "{} is not a whole number of 16-byte rows",
        T::WGSL_NAME
    );
    T::size() / 16
}

/// `fn NAME(i: u32) -> T`: element i of table `table`, whose rows hold `T`s one after another
/// (src/gpu/table.rs), each row loaded once; `reads` says which fields to skip or guard.
pub fn loader<T: GpuStruct>(name: &str, table: &str, reads: &[Read]) -> String {
    row_loader::<T>(name, &|i| format!("table_row({table}, {i})"), reads)
}

/// `loader` over rows that `row(index)` gives as WGSL `vec4<u32>` expressions (path state kept as
/// a table's rows, as `row_storer` writes them).
pub fn row_loader<T: GpuStruct>(
    name: &str,
    row: &dyn Fn(&str) -> String,
    reads: &[Read],
) -> String {
    let rows = rows_of::<T>();
    let fields = T::fields();
    let skipped = |f: &str| reads.iter().any(|r| matches!(r, Read::Skip(s) if *s == f));
    let guard = |f: &str| {
        reads.iter().find_map(|r| match r {
            Read::When {
                field,
                constant,
                otherwise,
            } if *field == f => Some((*constant, *otherwise)),
            _ => None,
        })
    };
    let mut body = format!("    let base = {rows}u * i;\n");
    // A row is loaded up front when a field read always needs it.
    for r in 0..rows {
        let needed = fields
            .iter()
            .any(|f| f.offset / 16 == r && !skipped(f.name) && guard(f.name).is_none());
        if needed {
            body += &format!("    let r{r} = {};\n", row(&format!("base + {r}u")));
        }
    }
    let mut args = Vec::new();
    for f in &fields {
        let (r, lane) = (f.offset / 16, f.offset % 16 / 4);
        if skipped(f.name) {
            args.push(format!("{}()", f.wgsl_type));
        } else if let Some((constant, otherwise)) = guard(f.name) {
            let row = row(&format!("base + {r}u"));
            body += &format!(
                "    var {name} = {otherwise};\n    if {constant} {{\n        {name} = {};\n    }}\n",
                extract(&row, lane, f.wgsl_type),
                name = f.name,
            );
            args.push(f.name.to_string());
        } else {
            args.push(extract(&format!("r{r}"), lane, f.wgsl_type));
        }
    }
    for r in reads {
        let f = match r {
            Read::Skip(f) => f,
            Read::When { field, .. } => field,
        };
        assert!(
            fields.iter().any(|x| x.name == *f),
            "{}: no field {f}",
            T::WGSL_NAME
        );
    }
    format!(
        "fn {name}(i: u32) -> {} {{\n{body}    return {}({});\n}}\n",
        T::WGSL_NAME,
        T::WGSL_NAME,
        args.join(", ")
    )
}

/// `fn NAME(i: u32, v: T)`: writes `v` as element i, its rows through `store(index, value)` (a
/// WGSL function of a row index and a `vec4<u32>`), for `row_loader`. Every field of `T` fills a
/// row of its own; a field that `guards` pairs with a WGSL constant is written only when that is
/// true (as a `Read::When` reads it).
pub fn row_storer<T: GpuStruct>(name: &str, store: &str, guards: &[(&str, &str)]) -> String {
    let rows = rows_of::<T>();
    let fields = T::fields();
    assert_eq!(fields.len(), rows, "{}: a field per row", T::WGSL_NAME);
    let mut body = format!("    let base = {rows}u * i;\n");
    for f in &fields {
        let value = match f.wgsl_type {
            "vec4<f32>" => format!("bitcast<vec4<u32>>(v.{})", f.name),
            "vec4<u32>" => format!("v.{}", f.name),
            other => panic!("{}: no row writer for {other}", T::WGSL_NAME),
        };
        let write = format!("{store}(base + {}u, {value});", f.offset / 16);
        match guards.iter().find(|(field, _)| *field == f.name) {
            Some((_, constant)) => {
                body += &format!("    if {constant} {{\n        {write}\n    }}\n")
            }
            None => body += &format!("    {write}\n"),
        }
    }
    for (field, _) in guards {
        assert!(
            fields.iter().any(|x| x.name == *field),
            "{}: no field {field}",
            T::WGSL_NAME
        );
    }
    format!("fn {name}(i: u32, v: {}) {{\n{body}}}\n", T::WGSL_NAME)
}

/// `const PREFIX_ROWS` (rows per element) and `const PREFIX_FIELD` (the row of each field that
/// starts one), for code that reads or writes single rows of a `row_loader`'s elements.
pub fn row_constants<T: GpuStruct>(prefix: &str) -> String {
    let mut s = format!("const {prefix}_ROWS: u32 = {}u;\n", rows_of::<T>());
    for f in T::fields().iter().filter(|f| f.offset % 16 == 0) {
        s += &format!(
            "const {prefix}_{}: u32 = {}u;\n",
            f.name.to_uppercase(),
            f.offset / 16
        );
    }
    s
}

/// `fn NAME(i: u32) -> type`: field `field` of element i of table `table` alone, one row read.
pub fn field_loader<T: GpuStruct>(name: &str, table: &str, field: &str) -> String {
    let rows = rows_of::<T>();
    let f = T::fields()
        .into_iter()
        .find(|f| f.name == field)
        .unwrap_or_else(|| panic!("{}: no field {field}", T::WGSL_NAME));
    let row = format!("table_row({table}, {rows}u * i + {}u)", f.offset / 16);
    format!(
        "fn {name}(i: u32) -> {} {{\n    return {};\n}}\n",
        f.wgsl_type,
        extract(&row, f.offset % 16 / 4, f.wgsl_type)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    gpu_struct! {
        /// A test struct.
        "Sample" pub struct Sample {
            /// First row.
            pub a: [f32; 4],
            pub b: u32,
            pub c: f32,
            pub d: i32,
            pub e: u32,
        }
    }

    #[test]
    fn declarations_and_loaders_follow_the_rust_layout() {
        let d = declaration::<Sample>();
        assert!(d.contains("// A test struct.\nstruct Sample {\n    // First row.\n    a: vec4<f32>,\n    b: u32,"), "{d}");
        let l = loader::<Sample>("load_sample", "things", &[Read::Skip("a")]);
        assert!(!l.contains("base + 0u"), "a skipped row is not loaded: {l}");
        assert!(
            l.contains(
                "return Sample(vec4<f32>(), r1.x, bitcast<f32>(r1.y), bitcast<i32>(r1.z), r1.w);"
            ),
            "{l}"
        );
        let f = field_loader::<Sample>("sample_c", "things", "c");
        assert!(
            f.contains("bitcast<f32>(table_row(things, 2u * i + 1u).y)"),
            "{f}"
        );
    }

    gpu_struct! {
        /// Rows of path state.
        "Rows" pub struct Rows {
            pub p: [f32; 4],
            pub q: [u32; 4],
            pub r: [f32; 4],
        }
    }

    #[test]
    fn row_storers_write_what_row_loaders_read() {
        let c = row_constants::<Rows>("ROWS");
        assert!(
            c.contains("const ROWS_ROWS: u32 = 3u;\nconst ROWS_P: u32 = 0u;\nconst ROWS_Q: u32 = 1u;\nconst ROWS_R: u32 = 2u;\n"),
            "{c}"
        );
        let w = row_storer::<Rows>("store_rows", "put", &[("r", "HAS_R")]);
        assert!(
            w.contains("fn store_rows(i: u32, v: Rows) {\n    let base = 3u * i;\n"),
            "{w}"
        );
        assert!(
            w.contains("    put(base + 0u, bitcast<vec4<u32>>(v.p));\n    put(base + 1u, v.q);\n"),
            "{w}"
        );
        assert!(
            w.contains("    if HAS_R {\n        put(base + 2u, bitcast<vec4<u32>>(v.r));\n    }\n"),
            "{w}"
        );
        let l = row_loader::<Rows>(
            "load_rows",
            &|i| format!("get({i})"),
            &[Read::When {
                field: "r",
                constant: "HAS_R",
                otherwise: "vec4<f32>(0.0)",
            }],
        );
        assert!(
            l.contains("let r0 = get(base + 0u);") && !l.contains("let r2"),
            "{l}"
        );
        assert!(
            l.contains("if HAS_R {\n        r = bitcast<vec4<f32>>(get(base + 2u));"),
            "{l}"
        );
    }
}
