//! What the plots and heatmaps share: the font of their labels. Behind the `cli` feature, with
//! plotters, so that the renderer builds without them.

/// The font the labels use (DejaVu Sans; licence in assets/fonts).
const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Makes the built-in font plotters' "sans-serif" (for every plot and heatmap we draw).
pub fn register_font() -> std::result::Result<(), String> {
    plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT)
        .map_err(|_| "the built-in font is unreadable".to_string())
}
