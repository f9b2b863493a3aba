//! `pathwave explain --draw FILE.svg|FILE.png`: the explained sample's paths projected over the
//! image. Vertices are dots, segments lines coloured by the subpath that sampled them (camera
//! blue, light orange, connection green, merge magenta; connections and merges dashed), each
//! labelled with the density of the vertex it reaches. The geometry is projected once
//! (`primitives`); the SVG writer and the PNG rasteriser (behind the `cli` feature, with
//! plotters) each draw that list.

use super::{Explanation, Segment};
use crate::scene::Camera;
use glam::Vec3;
use std::fmt::Write;

/// How far past the scene a segment to the environment is drawn, in scene units per unit of
/// the camera's distance.
const INFINITY_REACH: f32 = 100.0;

/// A dashed line's dash and gap, in drawing units (film pixels times the scale).
const DASH: (f32, f32) = (6.0, 4.0);

/// A colour of the drawing: its 8-bit sRGB and the same as SVG writes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Colour {
    rgb: [u8; 3],
    svg: &'static str,
}

/// The camera subpath's colour (and a dot's that no segment reaches).
const CAMERA: Colour = Colour {
    rgb: [0x22, 0xaa, 0xff],
    svg: "#2af",
};
/// The light subpath's.
const LIGHT: Colour = Colour {
    rgb: [0xff, 0x99, 0x00],
    svg: "#f90",
};
/// A connection's (emitter samples, shadow rays).
const CONNECTION: Colour = Colour {
    rgb: [0x44, 0xcc, 0x44],
    svg: "#4c4",
};
/// A merge's.
const MERGE: Colour = Colour {
    rgb: [0xee, 0x44, 0xee],
    svg: "#e4e",
};

/// The colour of a segment sampled on `subpath` (`Segment::subpath`).
fn colour(subpath: &str) -> Colour {
    match subpath {
        "light" => LIGHT,
        "connection" => CONNECTION,
        "merge" => MERGE,
        _ => CAMERA,
    }
}

/// Whether a segment sampled on `subpath` is dashed: what joins the two subpaths.
fn dashed(subpath: &str) -> bool {
    matches!(subpath, "connection" | "merge")
}

/// What the drawing is made of, in drawing units (film pixels times the scale, from the top
/// left), in the order drawn.
#[derive(Clone, Debug, PartialEq)]
enum Primitive {
    /// A segment, labelled at its middle.
    Line {
        from: (f32, f32),
        to: (f32, f32),
        colour: Colour,
        dashed: bool,
        label: String,
    },
    /// A vertex, named beside it.
    Dot {
        centre: (f32, f32),
        colour: Colour,
        name: String,
    },
}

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

/// `e`'s drawing, each film pixel `scale` units wide: every segment once (its first time in
/// the paths), then the vertices but the camera's and the environment's.
fn primitives(e: &Explanation, camera: &Camera, scale: f32) -> Vec<Primitive> {
    let position = |name: &str| -> Option<(Vec3, bool)> {
        let v = e.vertices.iter().find(|v| v.name == name)?;
        Some((Vec3::from_array(v.position), v.kind == "environment"))
    };
    let reach = INFINITY_REACH * camera.position.length().max(1.0);
    let segments: Vec<&Segment> = e.paths.iter().flat_map(|p| &p.segments).collect();
    let mut drawn: Vec<(&str, &str)> = Vec::new();
    let mut out = Vec::new();
    for seg in &segments {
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
        out.extend(line(camera, scale, seg, a, b));
    }
    for v in &e.vertices {
        if v.kind == "environment" || v.name == "x0" {
            continue;
        }
        if let Some((x, y)) = project(camera, Vec3::from_array(v.position)) {
            // The subpath that sampled it: of the first segment of a subpath that reaches it,
            // else leaves it (y0 on a light is the light path's), else of a connection (an
            // emitter sample).
            let joins = |s: &&Segment| dashed(s.subpath);
            let first = [
                segments.iter().find(|s| s.to == v.name && !joins(s)),
                segments.iter().find(|s| s.from == v.name && !joins(s)),
                segments.iter().find(|s| s.to == v.name),
                segments.iter().find(|s| s.from == v.name),
            ]
            .into_iter()
            .flatten()
            .next();
            out.push(Primitive::Dot {
                centre: (x * scale, y * scale),
                colour: first.map_or(CAMERA, |s| colour(s.subpath)),
                name: v.name.clone(),
            });
        }
    }
    out
}

/// One segment a..b as a line, labelled with the density of the vertex it reaches (a shadow
/// ray's, which has none, with its G); none for a connection to the pinhole (it projects to a
/// point) or one behind the camera.
fn line(camera: &Camera, scale: f32, seg: &Segment, a: Vec3, b: Vec3) -> Option<Primitive> {
    if seg.measure == "connection" && seg.to == "x0" {
        return None;
    }
    let (a, b) = clip(camera, a, b)?;
    let (p, q) = (project(camera, a)?, project(camera, b)?);
    let label = match seg.measure {
        "area" => format!("p_A {:.4}", seg.pdf_area),
        "solid angle" => format!("p_ω {:.4}", seg.pdf_area),
        "connection" => format!("G {:.4}", seg.g),
        _ => format!("p {:.4}", seg.pdf_area),
    };
    Some(Primitive::Line {
        from: (p.0 * scale, p.1 * scale),
        to: (q.0 * scale, q.1 * scale),
        colour: colour(seg.subpath),
        dashed: dashed(seg.subpath),
        label,
    })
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
    for p in primitives(e, camera, scale) {
        match p {
            Primitive::Line {
                from,
                to,
                colour,
                dashed,
                label,
            } => {
                let dash = if dashed {
                    format!(" stroke-dasharray=\"{} {}\"", DASH.0, DASH.1)
                } else {
                    String::new()
                };
                let _ = writeln!(
                    s,
                    "<line x1=\"{:.2}\" y1=\"{:.2}\" x2=\"{:.2}\" y2=\"{:.2}\" stroke=\"{}\" \
                     stroke-width=\"2\"{dash}/>\n\
                     <text x=\"{:.2}\" y=\"{:.2}\" font-size=\"11\" fill=\"white\" \
                     stroke=\"black\" stroke-width=\"0.3\">{label}</text>",
                    from.0,
                    from.1,
                    to.0,
                    to.1,
                    colour.svg,
                    (from.0 + to.0) * 0.5,
                    (from.1 + to.1) * 0.5
                );
            }
            Primitive::Dot {
                centre: (x, y),
                colour,
                name,
            } => {
                let _ = writeln!(
                    s,
                    "<circle cx=\"{x:.2}\" cy=\"{y:.2}\" r=\"4\" fill=\"{}\" stroke=\"black\"/>\
                     <text x=\"{:.2}\" y=\"{:.2}\" font-size=\"12\" fill=\"white\" \
                     stroke=\"black\" stroke-width=\"0.3\">{name}</text>",
                    colour.svg,
                    x + 5.0,
                    y - 5.0
                );
            }
        }
    }
    s.push_str("</svg>\n");
    s
}

/// The PNG of `e`'s paths over `background` (PNG bytes of the image, scaled up by nearest
/// neighbour; black where none), each film pixel drawn `scale` pixels wide: the same drawing
/// as `svg`.
#[cfg(feature = "cli")]
pub fn png(
    e: &Explanation,
    camera: &Camera,
    background: Option<&[u8]>,
    scale: f32,
) -> crate::Result<Vec<u8>> {
    use plotters::prelude::*;
    let path = std::path::Path::new("the drawing");
    let fail = |e: String| crate::Error::Image {
        path: path.to_path_buf(),
        message: format!("cannot draw the paths: {e}"),
    };
    let size = |n: u32| (n as f32 * scale).round().max(1.0) as u32;
    let (w, h) = (size(camera.width), size(camera.height));
    let mut rgb = background_pixels(background, w, h)?;
    crate::plot::register_font().map_err(fail)?;
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        for p in primitives(e, camera, scale) {
            rasterise(&root, &p).map_err(fail)?;
        }
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    crate::io::image::encode_rgb8_png(path, &rgb, w, h)
}

/// `w` × `h` RGB pixels of `png` scaled by nearest neighbour, or black.
#[cfg(feature = "cli")]
fn background_pixels(png: Option<&[u8]>, w: u32, h: u32) -> crate::Result<Vec<u8>> {
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    let Some(png) = png else {
        return Ok(rgb);
    };
    let image = image::load_from_memory_with_format(png, image::ImageFormat::Png)
        .map_err(|e| crate::Error::Image {
            path: "the background".into(),
            message: format!("cannot decode PNG: {e}"),
        })?
        .to_rgb8();
    let (bw, bh) = image.dimensions();
    if bw == 0 || bh == 0 {
        return Ok(rgb);
    }
    for y in 0..h {
        let sy = (u64::from(y) * u64::from(bh) / u64::from(h)) as u32;
        for x in 0..w {
            let sx = (u64::from(x) * u64::from(bw) / u64::from(w)) as u32;
            let o = (y as usize * w as usize + x as usize) * 3;
            rgb[o..o + 3].copy_from_slice(&image.get_pixel(sx, sy).0);
        }
    }
    Ok(rgb)
}

/// The PNG's bitmap, as plotters draws on it.
#[cfg(feature = "cli")]
type Area<'a> =
    plotters::drawing::DrawingArea<plotters::prelude::BitMapBackend<'a>, plotters::coord::Shift>;

/// How far outside the bitmap a line or a label is still drawn (it may reach in), in pixels.
#[cfg(feature = "cli")]
const MARGIN: f32 = 200.0;

/// The bitmap pixel that holds point `p`.
#[cfg(feature = "cli")]
fn pixel(p: (f32, f32)) -> (i32, i32) {
    (p.0.floor() as i32, p.1.floor() as i32)
}

/// The part of a..b within `MARGIN` of a `w` × `h` bitmap (Liang–Barsky), so that what is
/// rasterised stays small and in `i32`.
#[cfg(feature = "cli")]
fn clip_to_bitmap(a: (f32, f32), b: (f32, f32), w: u32, h: u32) -> Option<[(i32, i32); 2]> {
    if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
        return None;
    }
    let (lo, hi) = ((-MARGIN, -MARGIN), (w as f32 + MARGIN, h as f32 + MARGIN));
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for (p, q) in [
        (-dx, a.0 - lo.0),
        (dx, hi.0 - a.0),
        (-dy, a.1 - lo.1),
        (dy, hi.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else if p < 0.0 {
            t0 = t0.max(q / p);
        } else {
            t1 = t1.min(q / p);
        }
    }
    (t0 <= t1).then(|| {
        let at = |t: f32| pixel((a.0 + t * dx, a.1 + t * dy));
        [at(t0), at(t1)]
    })
}

/// One primitive on the bitmap: a line 2 pixels wide (dashed 6 on, 4 off) with its label at
/// its middle, or a dot of radius 4 with a black outline and its name above right.
#[cfg(feature = "cli")]
fn rasterise(area: &Area, p: &Primitive) -> std::result::Result<(), String> {
    use plotters::prelude::*;
    let err = |e: DrawingAreaErrorKind<_>| e.to_string();
    let (w, h) = area.dim_in_pixel();
    let paint = |c: Colour| RGBColor(c.rgb[0], c.rgb[1], c.rgb[2]);
    match p {
        Primitive::Line {
            from,
            to,
            colour,
            dashed,
            label,
        } => {
            if let Some(ends) = clip_to_bitmap(*from, *to, w, h) {
                let style = paint(*colour).stroke_width(2);
                if *dashed {
                    let (on, off) = (DASH.0 as i32, DASH.1 as i32);
                    area.draw(&plotters::element::DashedPathElement::new(
                        ends, on, off, style,
                    ))
                } else {
                    area.draw(&PathElement::new(ends.to_vec(), style))
                }
                .map_err(err)?;
            }
            let middle = ((from.0 + to.0) * 0.5, (from.1 + to.1) * 0.5);
            outlined_text(area, label, middle, 11)
        }
        Primitive::Dot {
            centre,
            colour,
            name,
        } => {
            let inside = |v: f32, n: u32| v > -MARGIN && v < n as f32 + MARGIN;
            if !(inside(centre.0, w) && inside(centre.1, h)) {
                return Ok(());
            }
            let c = pixel(*centre);
            area.draw(&Circle::new(c, 4, paint(*colour).filled()))
                .map_err(err)?;
            area.draw(&Circle::new(c, 4, RGBColor(0, 0, 0).stroke_width(1)))
                .map_err(err)?;
            outlined_text(area, name, (centre.0 + 5.0, centre.1 - 5.0), 12)
        }
    }
}

/// `text` in white with a black outline, `size` pixels high, its baseline's left end at `at`
/// (as SVG places text); nothing where that is far off the bitmap.
#[cfg(feature = "cli")]
fn outlined_text(
    area: &Area,
    text: &str,
    at: (f32, f32),
    size: u32,
) -> std::result::Result<(), String> {
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (w, h) = area.dim_in_pixel();
    let inside = |v: f32, n: u32| v > -MARGIN && v < n as f32 + MARGIN;
    if !(inside(at.0, w) && inside(at.1, h)) {
        return Ok(());
    }
    let (x, y) = pixel(at);
    let font = ("sans-serif", size).into_font();
    let pos = Pos::new(HPos::Left, VPos::Bottom);
    let black = font.clone().color(&BLACK).pos(pos);
    for (dx, dy) in [(-1, 0), (1, 0), (0, -1), (0, 1)] {
        area.draw(&Text::new(text, (x + dx, y + dy), black.clone()))
            .map_err(|e| e.to_string())?;
    }
    area.draw(&Text::new(text, (x, y), font.color(&WHITE).pos(pos)))
        .map_err(|e| e.to_string())
}

#[cfg(all(test, feature = "cli"))]
mod tests {
    use super::*;
    use crate::explain::{explain, Target};
    use crate::render::{Integrator, RenderJob};
    use crate::scene::Scene;
    use image::RgbImage;

    const SCALE: u32 = 4;

    /// The Cornell box at 32 × 32 and sample 0 of pixel (16, 20) explained (path tracing).
    fn cornell() -> (Scene, Explanation) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell.gltf");
        let scene = Scene::load_sized(&path, 32, 32).expect("the Cornell box");
        let bvh = crate::bvh::build_for_scene(&scene);
        let job = RenderJob {
            integrator: Integrator::Path,
            spp: 1,
            max_depth: 8,
            seed: 5,
            ..Default::default()
        };
        let target = Target {
            pixel: (16, 20),
            sample: 0,
        };
        let e = explain(&scene, &bvh, &job, target).expect("explained");
        (scene, e)
    }

    /// A 32 × 32 background whose pixel (x, y) is (8x, 8y, 40), as PNG.
    fn gradient() -> (Vec<u8>, impl Fn(u32, u32) -> [u8; 3]) {
        let colour = |x: u32, y: u32| [(8 * x) as u8, (8 * y) as u8, 40];
        let rgb: Vec<u8> = (0..32 * 32).flat_map(|i| colour(i % 32, i / 32)).collect();
        let png = crate::io::image::encode_rgb8_png("bg".as_ref(), &rgb, 32, 32).unwrap();
        (png, colour)
    }

    /// The pixels of a PNG.
    fn decode(png: &[u8]) -> RgbImage {
        image::load_from_memory_with_format(png, image::ImageFormat::Png)
            .expect("a PNG")
            .to_rgb8()
    }

    /// The bitmap pixel of world point `p` at `SCALE`.
    fn at(camera: &Camera, p: Vec3) -> (u32, u32) {
        let (x, y) = project(camera, p).expect("in front");
        let s = SCALE as f32;
        ((x * s).floor() as u32, (y * s).floor() as u32)
    }

    #[test]
    fn the_png_is_the_background_scaled_up_with_x1_s_dot_over_it() {
        let (scene, e) = cornell();
        let (background, colour) = gradient();
        let png = png(&e, &scene.camera, Some(&background), SCALE as f32).unwrap();
        let image = decode(&png);
        assert_eq!(image.dimensions(), (32 * SCALE, 32 * SCALE));
        let x1 = e.vertices.iter().find(|v| v.name == "x1").expect("x1");
        let (cx, cy) = at(&scene.camera, Vec3::from_array(x1.position));
        assert_eq!(
            image.get_pixel(cx, cy).0,
            CAMERA.rgb,
            "x1's dot at ({cx}, {cy})"
        );
        assert_eq!((cx / SCALE, cy / SCALE), (16, 20), "x1 in its pixel");
        // Where the drawing leaves a black background black and a white one white, it leaves
        // the gradient as it is: scaled up by nearest neighbour.
        let over =
            |b: Option<&[u8]>| decode(&super::png(&e, &scene.camera, b, SCALE as f32).unwrap());
        let white = crate::io::image::encode_rgb8_png("bg".as_ref(), &[255; 32 * 32 * 3], 32, 32);
        let (bare, white) = (over(None), over(Some(&white.unwrap())));
        let untouched: Vec<(u32, u32)> = (0..image.height())
            .flat_map(|y| (0..image.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                bare.get_pixel(x, y).0 == [0; 3] && white.get_pixel(x, y).0 == [255; 3]
            })
            .collect();
        assert!(
            untouched.len() > image.len() / 3 / 2,
            "most of the drawing is background"
        );
        for (x, y) in untouched {
            assert_eq!(
                image.get_pixel(x, y).0,
                colour(x / SCALE, y / SCALE),
                "background at ({x}, {y})"
            );
        }
    }

    /// `cornell()`'s explanation with its paths replaced by three of known places: camera
    /// x1 → x2 across the middle, a connection x2 → y2 upwards and a light segment y1 → y2
    /// near the top (film positions (8.3, 16.3), (24.3, 16.3), (24.3, 4.3), (8.3, 4.3)).
    fn known_paths(scene: &Scene, e: &Explanation) -> Explanation {
        let camera = &scene.camera;
        let point = |fx: f32, fy: f32| camera.position + camera.ray_direction(fx, fy) * 1.5;
        let vertex = |name: &str, p: Vec3| {
            let mut v = e.vertices[1].clone();
            v.name = name.into();
            v.kind = "surface";
            v.position = p.to_array();
            v
        };
        let mut vertices = vec![e.vertices[0].clone()];
        vertices.push(vertex("x1", point(8.3, 16.3)));
        vertices.push(vertex("x2", point(24.3, 16.3)));
        vertices.push(vertex("y1", point(8.3, 4.3)));
        vertices.push(vertex("y2", point(24.3, 4.3)));
        let segment = |from: &str, to: &str, subpath: &'static str| {
            let mut s = e.paths[0].segments[0].clone();
            (s.from, s.to, s.subpath) = (from.into(), to.into(), subpath);
            (s.measure, s.pdf_area) = ("area", 0.1234);
            s
        };
        let path = |segments: Vec<Segment>| {
            let mut p = e.paths[0].clone();
            p.segments = segments;
            p
        };
        let camera_path = vec![segment("x0", "x1", "camera"), segment("x1", "x2", "camera")];
        let mut connected = camera_path.clone();
        connected.push(segment("x2", "y2", "connection"));
        Explanation {
            vertices,
            paths: vec![
                path(camera_path),
                path(connected),
                path(vec![segment("y1", "y2", "light")]),
            ],
            ..e.clone()
        }
    }

    #[test]
    fn the_png_colours_segments_by_subpath_and_dashes_the_connection() {
        let (scene, e) = cornell();
        let known = known_paths(&scene, &e);
        let image = decode(&png(&known, &scene.camera, None, SCALE as f32).unwrap());
        let camera = &scene.camera;
        let place = |name: &str| {
            let v = known.vertices.iter().find(|v| v.name == name).unwrap();
            at(camera, Vec3::from_array(v.position))
        };
        let (x1, x2, y1, y2) = (place("x1"), place("x2"), place("y1"), place("y2"));
        // The dots: x1 and x2 reached by the camera path, y2 by the light segment (and the
        // connection, which yields to it), y1 by none (the light segment's that leaves it).
        for ((x, y), c, name) in [
            (x1, CAMERA, "x1"),
            (x2, CAMERA, "x2"),
            (y2, LIGHT, "y2"),
            (y1, LIGHT, "y1"),
        ] {
            assert_eq!(image.get_pixel(x, y).0, c.rgb, "{name}'s dot at ({x}, {y})");
        }
        // A 2-pixel line holds its colour at a point before its middle (where its label
        // starts): the row through it or the one above.
        let on_line = |a: (u32, u32), b: (u32, u32), t: f32| {
            let x = (a.0 as f32 + (b.0 as f32 - a.0 as f32) * t) as u32;
            let y = (a.1 as f32 + (b.1 as f32 - a.1 as f32) * t) as u32;
            [image.get_pixel(x, y).0, image.get_pixel(x, y - 1).0]
        };
        assert!(
            on_line(x1, x2, 0.4).contains(&CAMERA.rgb),
            "{:?}",
            on_line(x1, x2, 0.4)
        );
        assert!(
            on_line(y1, y2, 0.4).contains(&LIGHT.rgb),
            "{:?}",
            on_line(y1, y2, 0.4)
        );
        // The connection, between x2's dot and its label: dashes, and gaps of background.
        let column: Vec<[u8; 3]> = (y2.1 + 26..x2.1 - 6)
            .map(|y| image.get_pixel(x2.0, y).0)
            .collect();
        assert!(column.contains(&CONNECTION.rgb), "no dash in {column:?}");
        assert!(column.contains(&[0; 3]), "no gap in {column:?}");
        assert!(
            column.iter().all(|c| *c == CONNECTION.rgb || *c == [0; 3]),
            "{column:?}"
        );
        // The same lines in the SVG, the connection alone dashed.
        let svg = svg(&known, camera, None, SCALE as f32);
        assert_eq!(svg.matches("stroke=\"#2af\"").count(), 2, "{svg}");
        assert_eq!(svg.matches("stroke=\"#f90\"").count(), 1, "{svg}");
        assert_eq!(
            svg.matches("stroke=\"#4c4\" stroke-width=\"2\" stroke-dasharray")
                .count(),
            1
        );
        assert_eq!(svg.matches("p_A 0.1234").count(), 4);
    }
}
