//! No function in src/ (nor in the Python bindings' python/src/) is longer than 100 lines, from
//! `fn` to its closing brace.

mod common;

use common::rust_files;
use std::path::Path;

const MAX_LINES: usize = 100;

/// The name of the function a line starts (`fn name`, after any qualifiers), if it does.
fn starts_function(line: &str) -> Option<String> {
    let mut words = line.split_whitespace().peekable();
    while let Some(w) = words.next() {
        match w {
            "pub" | "const" | "unsafe" | "async" | "extern" | "\"C\"" | "default" => continue,
            w if w.starts_with("pub(") => continue,
            "fn" => {
                let name: String = words
                    .next()?
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                return Some(name);
            }
            _ => return None,
        }
    }
    None
}

/// A line's code for counting braces: strings, characters and comments blanked out.
fn braces(line: &str) -> (usize, usize) {
    let code = line.split("//").next().unwrap_or("");
    let (mut open, mut close, mut in_string, mut escaped) = (0, 0, false, false);
    let chars: Vec<char> = code.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if in_string {
            match (escaped, c) {
                (true, _) => escaped = false,
                (false, '\\') => escaped = true,
                (false, '"') => in_string = false,
                _ => {}
            }
        } else if c == '"' {
            in_string = true;
        } else if c == '\'' && i + 2 < chars.len() && chars[i + 2] == '\'' {
            i += 2; // a character literal such as '{'
        } else if c == '{' {
            open += 1;
        } else if c == '}' {
            close += 1;
        }
        i += 1;
    }
    (open, close)
}

/// Every function of a file with its length in lines, from `fn` to its closing brace.
fn functions(text: &str) -> Vec<(String, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let Some(name) = starts_function(line) else {
            continue;
        };
        let (mut depth, mut started) = (0usize, false);
        for (j, l) in lines.iter().enumerate().skip(i) {
            let (open, close) = braces(l);
            if !started && open == 0 && l.trim_end().ends_with(';') {
                break; // a declaration without a body
            }
            started |= open > 0;
            depth = (depth + open).saturating_sub(close);
            if started && depth == 0 {
                out.push((name.clone(), j - i + 1));
                break;
            }
        }
    }
    out
}

#[test]
fn no_function_is_longer_than_100_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    rust_files(&root.join("python/src"), &mut files);
    files.sort();
    let mut long = Vec::new();
    for file in &files {
        let name = file
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let text = std::fs::read_to_string(file).unwrap();
        for (function, lines) in functions(&text) {
            if lines > MAX_LINES {
                long.push(format!("{name}: {function} has {lines} lines"));
            }
        }
    }
    assert!(
        long.is_empty(),
        "functions over {MAX_LINES} lines (split them):\n{}",
        long.join("\n")
    );
}

#[test]
fn the_count_runs_from_fn_to_its_closing_brace() {
    let text = "pub fn a() {\n    let s = \"}\";\n    if x { '{' }\n}\nfn b();\nfn c() {}\n";
    assert_eq!(
        functions(text),
        [("a".to_string(), 4), ("c".to_string(), 1)]
    );
}
