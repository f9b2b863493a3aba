//! One log-log plot per scene: relMSE against seconds, a line per configuration (ours solid
//! with dots, the peer's thin with circles), the thresholds and the reference's floor in grey.

use super::curve::THRESHOLDS;
use super::report::SceneReport;
use crate::{Error, Result};
use std::path::Path;

/// Writes the plot of `scene` as a PNG at `path` (under a temporary name, then renamed).
pub fn write(scene: &SceneReport, path: &Path) -> Result<()> {
    use plotters::prelude::*;
    let fail = |e: String| Error::Image {
        path: path.to_path_buf(),
        message: format!("cannot draw the plot: {e}"),
    };
    crate::plot::register_font().map_err(fail)?;
    let (w, h) = (800u32, 520u32);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw(&root, scene).map_err(fail)?;
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    crate::io::image::write_rgb8_png(path, &rgb, w, h)
}

/// The axes' ranges: seconds and relMSE over every point, padded, never empty.
fn ranges(scene: &SceneReport) -> ((f64, f64), (f64, f64)) {
    let points = scene.curves.iter().flat_map(|c| &c.points);
    let (mut t, mut e) = ((f64::MAX, f64::MIN), (f64::MAX, f64::MIN));
    for p in points.filter(|p| p.seconds > 0.0 && p.rel_mse > 0.0) {
        t = (t.0.min(p.seconds), t.1.max(p.seconds));
        e = (e.0.min(p.rel_mse), e.1.max(p.rel_mse));
    }
    if t.0 > t.1 {
        return ((1e-2, 10.0), (1e-3, 1.0));
    }
    let floor = scene.reference.as_ref().map_or(e.0, |r| r.floor.max(1e-12));
    let e = (e.0.min(THRESHOLDS[2]).min(floor), e.1.max(THRESHOLDS[0]));
    ((t.0 / 1.5, t.1 * 1.5), (e.0 / 2.0, e.1 * 1.5))
}

/// Strong colours that stay apart on white (ColorBrewer's Set1, then darker ones).
const COLOURS: [plotters::style::RGBColor; 14] = {
    use plotters::style::RGBColor as C;
    [
        C(228, 26, 28),
        C(55, 126, 184),
        C(77, 175, 74),
        C(152, 78, 163),
        C(255, 127, 0),
        C(166, 86, 40),
        C(247, 129, 191),
        C(0, 0, 0),
        C(0, 150, 150),
        C(130, 130, 0),
        C(0, 0, 160),
        C(140, 0, 0),
        C(0, 100, 0),
        C(110, 110, 110),
    ]
};

type Area<'a> =
    plotters::drawing::DrawingArea<plotters::prelude::BitMapBackend<'a>, plotters::coord::Shift>;

fn draw(area: &Area, scene: &SceneReport) -> std::result::Result<(), String> {
    use plotters::prelude::*;
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let ((t0, t1), (e0, e1)) = ranges(scene);
    let caption = format!(
        "{}: relMSE against render seconds ({}x{})",
        scene.name, scene.size, scene.size
    );
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d((t0..t1).log_scale(), (e0..e1).log_scale())
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("seconds")
        .y_desc("relMSE")
        .x_label_formatter(&|x| format!("{x:.2}"))
        .y_label_formatter(&|y| format!("{y:.0e}"))
        .draw()
        .map_err(|e| err(&e))?;
    let mut guides: Vec<(f64, RGBColor)> = THRESHOLDS
        .iter()
        .map(|&t| (t, RGBColor(170, 170, 170)))
        .collect();
    if let Some(r) = &scene.reference {
        guides.push((r.floor, RGBColor(220, 120, 120)));
    }
    for (y, colour) in guides.into_iter().filter(|g| g.0 > e0 && g.0 < e1) {
        chart
            .draw_series(LineSeries::new([(t0, y), (t1, y)], colour.stroke_width(1)))
            .map_err(|e| err(&e))?;
    }
    for (k, c) in scene
        .curves
        .iter()
        .filter(|c| !c.points.is_empty())
        .enumerate()
    {
        let colour = COLOURS[k % COLOURS.len()].to_rgba();
        let pts: Vec<(f64, f64)> = c
            .points
            .iter()
            .filter(|p| p.seconds > 0.0 && p.rel_mse > 0.0)
            .map(|p| (p.seconds, p.rel_mse))
            .collect();
        let (width, peer) = if c.is_peer() { (1, true) } else { (2, false) };
        chart
            .draw_series(LineSeries::new(pts.clone(), colour.stroke_width(width)))
            .map_err(|e| err(&e))?
            .label(c.label())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
            });
        let marks = pts.into_iter().map(move |p| {
            if peer {
                Circle::new(p, 3, colour.stroke_width(1))
            } else {
                Circle::new(p, 2, colour.filled())
            }
        });
        chart.draw_series(marks).map_err(|e| err(&e))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 11))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))
}
