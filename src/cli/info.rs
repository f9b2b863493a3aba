//! `pathwave info`: how a part was made, with checksums of its image and sums; or, for a glTF
//! file, what it holds (`scene_info`).

use anyhow::Result;
use pathwave::film::part::Part;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct InfoArgs {
    /// An EXR written by `pathwave render` or `pathwave merge`, or a glTF scene (.gltf, .glb).
    #[arg(value_name = "PART_OR_SCENE")]
    pub part: PathBuf,
}

/// `pathwave info`: the part's description and checksums, or the scene's description, as JSON
/// on stdout.
pub fn run(args: &InfoArgs) -> Result<()> {
    if super::has_extension(&args.part, "gltf") || super::has_extension(&args.part, "glb") {
        let json = super::scene_info::describe(&args.part)?;
        return print_json(&json);
    }
    let p = Part::load(&args.part)?;
    let mut json = serde_json::to_value(&p.info)?;
    let image: Vec<u8> = p
        .image()
        .pixels
        .iter()
        .flat_map(|v| v.to_array())
        .flat_map(f32::to_le_bytes)
        .collect();
    let sums: Vec<u8> = p
        .sums
        .sums
        .iter()
        .flatten()
        .flat_map(|s| s.to_le_bytes())
        .collect();
    json["image_sha256"] = sha256_hex(&image).into();
    json["sums_sha256"] = sha256_hex(&sums).into();
    print_json(&json)
}

/// Prints `json` on stdout; a closed pipe (`| head`) is an error, not a panic.
fn print_json(json: &serde_json::Value) -> Result<()> {
    use std::io::Write;
    writeln!(
        std::io::stdout().lock(),
        "{}",
        serde_json::to_string_pretty(json)?
    )?;
    Ok(())
}

fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
