//! PNG line plots (plotters, drawn in memory, encoded with `png`, written atomically).

use isomorph_core::io::AtomicFile;
use isomorph_core::{CoreError, Result};
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// DejaVu Sans (free licence, see `DejaVuSans-LICENSE.txt`), bundled so plots have text on
/// any machine, with no font configuration.
const FONT: &[u8] = include_bytes!("plot/DejaVuSans.ttf");

static REGISTER: Once = Once::new();

pub(crate) fn register_font() {
    REGISTER.call_once(|| {
        // A bad bundled font is a build bug, not an input error; plots then lack text.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A named series of points, drawn as a line (or as markers if `points`).
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// The points.
    pub data: Vec<(f64, f64)>,
    /// Draw markers instead of a line.
    pub points: bool,
}

pub(crate) fn plot_error(e: impl std::fmt::Display) -> CoreError {
    CoreError::invalid("plot", format!("a drawable plot ({e})"))
}

/// Draws `series` into a PNG at `path`.
pub fn line_plot(path: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series]) -> Result<()> {
    register_font();
    let (w, h) = (900u32, 600u32);
    let mut buffer = vec![0u8; (w * h * 3) as usize];
    let finite = series.iter().flat_map(|s| s.data.iter()).filter(|(x, y)| x.is_finite() && y.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in finite {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !(x0.is_finite() && y0.is_finite()) {
        return Err(CoreError::invalid("plot", "at least one finite point"));
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if y1 <= y0 {
        y1 = y0 + 1.0;
    }
    let pad = 0.05 * (y1 - y0);
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 24))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(plot_error)?;
        let colours = [BLUE, RED, GREEN, MAGENTA, CYAN, BLACK];
        for (k, s) in series.iter().enumerate() {
            let colour = colours[k % colours.len()];
            let data = s.data.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite());
            if s.points {
                chart
                    .draw_series(data.map(|p| Circle::new(p, 3, colour.filled())))
                    .map_err(plot_error)?
                    .label(s.label.clone())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 3, colour.filled()));
            } else {
                chart
                    .draw_series(LineSeries::new(data, colour.stroke_width(2)))
                    .map_err(plot_error)?
                    .label(s.label.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    write_png(path, &buffer, w, h)
}

/// Encodes an RGB buffer of `w x h` pixels as PNG and writes it atomically to `path`.
pub fn write_png(path: &Path, rgb: &[u8], w: u32, h: u32) -> Result<()> {
    let mut png_bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut png_bytes, w, h);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(plot_error)?;
        writer.write_image_data(rgb).map_err(plot_error)?;
    }
    let mut file = AtomicFile::create(path)?;
    file.write_bytes(&png_bytes)?;
    file.commit()
}
