//! `pathwave explain --draw FILE.svg`: the explained sample's paths projected over the image.
//! Vertices are dots, the camera path's segments solid lines, emitter samples' connections
//! dashed, each segment labelled with the density of the vertex it reaches.

use super::{Explanation, Segment};
use crate::scene::Camera;
use glam::Vec3;
use std::fmt::Write;

/// How far past the scene a segment to the environment is drawn, in scene units per unit of
/// the camera's distance.
const INFINITY_REACH: f32 = 100.0;

/// Film coordinates (pixels from the top left) of world point `p`, where it lies in front of
/// the camera.
fn project(camera: &Camera, p: Vec3) -> Option<(f32, f32)> {
    let d = p - camera.position;
    let z = d.dot(camera.forward);
    if z <= 1e-6 {
        return None;
    }
    let x = d.dot(camera.right) / (z * camera.tan_half_fov_x());
    let y = d.dot(camera.up) / (z * camera.tan_half_fov_y);
    Some((
        0.5 * (x + 1.0) * camera.width as f32,
        0.5 * (1.0 - y) * camera.height as f32,
    ))
}

/// The segment a..b cut to the part in front of the camera (z ≥ a small distance).
fn clip(camera: &Camera, a: Vec3, b: Vec3) -> Option<(Vec3, Vec3)> {
    let near = 1e-3;
    let za = (a - camera.position).dot(camera.forward);
    let zb = (b - camera.position).dot(camera.forward);
    match (za >= near, zb >= near) {
        (true, true) => Some((a, b)),
        (false, false) => None,
        (true, false) => Some((a, a + (b - a) * ((za - near) / (za - zb)))),
        (false, true) => Some((b + (a - b) * ((zb - near) / (zb - za)), b)),
    }
}

/// The SVG of `e`'s paths over `background` (PNG bytes of the image, or none), each film pixel
/// drawn `scale` units wide.
pub fn svg(e: &Explanation, camera: &Camera, background: Option<&[u8]>, scale: f32) -> String {
    let (w, h) = (camera.width as f32 * scale, camera.height as f32 * scale);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">"
    );
    if let Some(png) = background {
        let _ = writeln!(
            s,
            "<image width=\"{w}\" height=\"{h}\" href=\"data:image/png;base64,{}\"/>",
            crate::io::base64::encode(png)
        );
    }
    let position = |name: &str| -> Option<(Vec3, bool)> {
        let v = e.vertices.iter().find(|v| v.name == name)?;
        Some((Vec3::from_array(v.position), v.kind == "environment"))
    };
    let reach = INFINITY_REACH * camera.position.length().max(1.0);
    let mut drawn: Vec<(&str, &str)> = Vec::new();
    for seg in e.paths.iter().flat_map(|p| &p.segments) {
        if drawn.contains(&(seg.from.as_str(), seg.to.as_str())) {
            continue;
        }
        drawn.push((&seg.from, &seg.to));
        let (Some((a, _)), Some((b, at_infinity))) = (position(&seg.from), position(&seg.to))
        else {
            continue;
        };
        // The environment's "position" is a direction: draw far along it.
        let b = if at_infinity { a + b * reach } else { b };
        draw_segment(&mut s, camera, scale, seg, a, b);
    }
    for v in &e.vertices {
        if v.kind == "environment" || v.name == "x0" {
            continue;
        }
        if let Some((x, y)) = project(camera, Vec3::from_array(v.position)) {
            let (x, y) = (x * scale, y * scale);
            let fill = if v.name.starts_with('y') {
                "#f90"
            } else {
                "#2af"
            };
            let _ = writeln!(
                s,
                "<circle cx=\"{x:.2}\" cy=\"{y:.2}\" r=\"4\" fill=\"{fill}\" stroke=\"black\"/>\
                 <text x=\"{:.2}\" y=\"{:.2}\" font-size=\"12\" fill=\"white\" stroke=\"black\" \
                 stroke-width=\"0.3\">{}</text>",
                x + 5.0,
                y - 5.0,
                v.name
            );
        }
    }
    s.push_str("</svg>\n");
    s
}

/// One segment as a line (dashed for an emitter sample's connection), labelled at its middle
/// with the density of the vertex it reaches.
fn draw_segment(s: &mut String, camera: &Camera, scale: f32, seg: &Segment, a: Vec3, b: Vec3) {
    // A connection to the pinhole projects to a point.
    if seg.measure == "connection" {
        return;
    }
    let Some((a, b)) = clip(camera, a, b) else {
        return;
    };
    let (Some(p), Some(q)) = (project(camera, a), project(camera, b)) else {
        return;
    };
    let (stroke, dash) = match seg.sampled_by {
        "emitter" => ("#f90", " stroke-dasharray=\"6 4\""),
        _ => ("#2af", ""),
    };
    let _ = writeln!(
        s,
        "<line x1=\"{:.2}\" y1=\"{:.2}\" x2=\"{:.2}\" y2=\"{:.2}\" stroke=\"{stroke}\" \
         stroke-width=\"2\"{dash}/>",
        p.0 * scale,
        p.1 * scale,
        q.0 * scale,
        q.1 * scale
    );
    let label = match seg.measure {
        "area" => format!("p_A {:.4}", seg.pdf_area),
        "solid angle" => format!("p_ω {:.4}", seg.pdf_area),
        _ => format!("p {:.4}", seg.pdf_area),
    };
    let _ = writeln!(
        s,
        "<text x=\"{:.2}\" y=\"{:.2}\" font-size=\"11\" fill=\"white\" stroke=\"black\" \
         stroke-width=\"0.3\">{label}</text>",
        (p.0 + q.0) * 0.5 * scale,
        (p.1 + q.1) * 0.5 * scale
    );
}
