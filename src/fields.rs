//! `isomorph fields TRAJ --frame K`: smooth-particle fields of one trajectory frame on a
//! regular mesh ([`isomorph_core::fields`]), written as CSV and, in 2D, drawn as a PNG map
//! with a colour bar.

use crate::plot::{plot_error, register_font};
use isomorph_core::fields::{FieldGrid, smooth_fields};
use isomorph_core::geometry::SimulationBox;
use isomorph_core::io::{read_extxyz_frame_at, write_file_atomically};
use isomorph_core::kernel::Lucy;
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result, Vector};
use plotters::prelude::*;
use serde::Serialize;
use std::path::Path;

/// What `isomorph fields` asks for.
#[derive(Clone, Debug)]
pub struct FieldsOptions {
    /// Frame index (0 is the first; negative counts from the end, -1 the last).
    pub frame: i64,
    /// Dimension of the trajectory's states.
    pub dimension: usize,
    /// Lucy smoothing length of the averages.
    pub h: f64,
    /// Nodes per axis (default: one per unit length, at least 1).
    pub grid: Option<Vec<usize>>,
    /// The field the PNG map shows.
    pub field: String,
}

/// What was written.
#[derive(Clone, Debug, Serialize)]
pub struct FieldsReport {
    /// The frame used (0-based).
    pub frame: usize,
    /// Frames in the file.
    pub frames: usize,
    /// Nodes per axis.
    pub grid: Vec<usize>,
    /// Field names in the CSV.
    pub fields: Vec<String>,
    /// Smallest and largest finite value of the mapped field.
    pub range: (f64, f64),
    /// Files written.
    pub files: Vec<String>,
}

/// `bx` widened along its non-periodic axes to hold every position: after an open
/// stage particles can be anywhere, and the map should show them all.
fn covering_box<const D: usize>(bx: &SimulationBox<D>, positions: &[Vector<D>]) -> Result<SimulationBox<D>> {
    let mut lower = *bx.lower();
    let mut upper = bx.upper();
    for a in (0..D).filter(|&a| !bx.is_periodic(a)) {
        for x in positions {
            lower[a] = lower[a].min(x[a]);
            upper[a] = upper[a].max(x[a]);
        }
    }
    SimulationBox::new(lower, upper - lower, *bx.boundaries())
}

/// The dimension to read `trajectory` in: the file's, where its first header says (our
/// `boundaries="..."` field has one kind per axis), checked against `asked` (`--dimension`);
/// otherwise `asked`, or 2.
pub fn trajectory_dimension(trajectory: &Path, asked: Option<usize>) -> Result<usize> {
    use std::io::{BufRead, Read};
    let name = trajectory.display().to_string();
    let file = std::fs::File::open(trajectory).map_err(|e| CoreError::io(name.clone(), e))?;
    // Two lines at most, each of bounded length: the header is all that is needed.
    let mut reader = std::io::BufReader::new(file.take(1 << 20));
    let mut header = String::new();
    for _ in 0..2 {
        header.clear();
        if reader.read_line(&mut header).map_err(|e| CoreError::io(name.clone(), e))? == 0 {
            break;
        }
    }
    let file_dimension = header.find("boundaries=\"").and_then(|at| {
        let rest = &header[at + "boundaries=\"".len()..];
        rest.find('"').map(|end| rest[..end].split_whitespace().count()).filter(|d| (1..=3).contains(d))
    });
    match (file_dimension, asked) {
        (Some(f), Some(a)) if f != a => Err(CoreError::invalid(
            "--dimension",
            format!("the dimension of {name}, whose header has {f} boundaries (one per axis): {f}, got {a}"),
        )),
        (Some(f), _) => Ok(f),
        (None, Some(a)) => Ok(a),
        (None, None) => Ok(2),
    }
}

/// Computes the fields of frame `options.frame` of `trajectory` and writes
/// `out_dir/fields_K.csv` and (2D) `out_dir/fields_K_FIELD.png`.
pub fn fields_command(trajectory: &Path, out_dir: &Path, options: &FieldsOptions) -> Result<FieldsReport> {
    crate::with_dimension!(options.dimension, fields_d(trajectory, out_dir, options))
}

fn fields_d<const D: usize>(trajectory: &Path, out_dir: &Path, options: &FieldsOptions) -> Result<FieldsReport> {
    let (grid, k, count) = trajectory_fields::<D>(trajectory, options)?;
    let values = grid.field(&options.field)?;
    let finite = values.iter().copied().filter(|v| v.is_finite());
    let range = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    std::fs::create_dir_all(out_dir).map_err(|e| CoreError::io(out_dir.display().to_string(), e))?;
    let csv = out_dir.join(format!("fields_{k}.csv"));
    write_file_atomically(&csv, &grid.to_csv())?;
    let mut files = vec![csv.display().to_string()];
    if D == 2 {
        let png = out_dir.join(format!("fields_{k}_{}.png", options.field));
        let title = format!("{} of frame {k} (h = {})", options.field, options.h);
        field_map(&grid, &options.field, &png, &title)?;
        files.push(png.display().to_string());
    }
    Ok(FieldsReport { frame: k, frames: count, grid: grid.counts.to_vec(), fields: grid.names.clone(), range, files })
}

/// The fields of frame `options.frame` of `trajectory` (what `isomorph fields` writes), with
/// the frame's index (0-based) and the number of frames in the file.
pub fn trajectory_fields<const D: usize>(
    trajectory: &Path,
    options: &FieldsOptions,
) -> Result<(FieldGrid<D>, usize, usize)> {
    let name = trajectory.display().to_string();
    let (frame, count) = read_extxyz_frame_at::<D>(trajectory, options.frame, "--frame")?;
    let k = if options.frame < 0 { count as i64 + options.frame } else { options.frame };
    let k = usize::try_from(k)
        .map_err(|_| CoreError::invalid("--frame", format!("a frame of {name}, got {}", options.frame)))?;
    let bx = frame.simulation_box()?.ok_or_else(|| {
        CoreError::invalid(
            "trajectory",
            format!("frames with a Lattice (box) in their header; frame {k} of {name} has none"),
        )
    })?;
    let grid = state_fields(&frame.state, &bx, options.h, options.grid.as_deref())?;
    Ok((grid, k, count))
}

/// The smooth-particle fields of `state` with Lucy's kernel of smoothing length `h`, on a mesh
/// of `grid` nodes per axis (default: one per unit length) over `bx`, widened along its open
/// axes to hold every particle.
pub fn state_fields<const D: usize>(
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
    h: f64,
    grid: Option<&[usize]>,
) -> Result<FieldGrid<D>> {
    let bx = covering_box(bx, &state.positions)?;
    let counts: [usize; D] = match grid {
        Some(g) if g.len() != D => {
            return Err(CoreError::invalid("--grid", format!("{D} node counts (one per axis), got {}", g.len())));
        }
        Some(g) => std::array::from_fn(|a| g[a]),
        None => std::array::from_fn(|a| (bx.lengths()[a].round() as usize).max(1)),
    };
    let kernel = Lucy::new(D, h).map_err(|e| match e {
        CoreError::Invalid { expected, .. } => CoreError::invalid("--h", expected),
        other => other,
    })?;
    smooth_fields(state, &bx, &kernel, counts)
}

/// A perceptually ordered blue-to-yellow colour map (viridis-like, five stops).
fn colour(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] =
        [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * 4.0;
    let i = (x.floor() as usize).min(3);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + f * (q - p)).round().clamp(0.0, 255.0) as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Draws one field of a 2D grid as a map with a colour bar into a PNG at `path`.
pub fn field_map<const D: usize>(grid: &FieldGrid<D>, field: &str, path: &Path, title: &str) -> Result<()> {
    if D != 2 {
        return Err(CoreError::invalid("fields", format!("a 2D grid for a map, got {D}D")));
    }
    register_font();
    let values = grid.field(field)?;
    let (mut lo, mut hi) = values
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return Err(CoreError::invalid("fields", format!("at least one finite value of {field}")));
    }
    if hi <= lo {
        let pad = if lo == 0.0 { 1.0 } else { 1e-6 * lo.abs() };
        lo -= pad;
        hi += pad;
    }
    let (x0, y0) = (grid.lower[0], grid.lower[1]);
    let (x1, y1) = (x0 + grid.spacing[0] * grid.counts[0] as f64, y0 + grid.spacing[1] * grid.counts[1] as f64);
    let (w, h) = (1000u32, 700u32);
    let mut buffer = vec![0u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_error)?;
        let (main, bar) = root.split_horizontally(w - 140);
        let mut chart = ChartBuilder::on(&main)
            .caption(title, ("sans-serif", 24))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x")
            .y_desc("y")
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(plot_error)?;
        let (dx, dy) = (grid.spacing[0], grid.spacing[1]);
        chart
            .draw_series((0..grid.len()).map(|k| {
                let idx = grid.index_of(k);
                let (cx, cy) = (x0 + idx[0] as f64 * dx, y0 + idx[1] as f64 * dy);
                let v = values[k];
                let fill = if v.is_finite() { colour((v - lo) / (hi - lo)).filled() } else { WHITE.filled() };
                Rectangle::new([(cx, cy), (cx + dx, cy + dy)], fill)
            }))
            .map_err(plot_error)?;
        let mut scale = ChartBuilder::on(&bar)
            .margin_top(55)
            .margin_bottom(60)
            .margin_right(10)
            .y_label_area_size(80)
            .caption(field, ("sans-serif", 18))
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(plot_error)?;
        scale
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(plot_error)?;
        let steps = 200;
        scale
            .draw_series((0..steps).map(|s| {
                let a = lo + (hi - lo) * s as f64 / steps as f64;
                let b = lo + (hi - lo) * (s + 1) as f64 / steps as f64;
                Rectangle::new([(0.0, a), (1.0, b)], colour((s as f64 + 0.5) / steps as f64).filled())
            }))
            .map_err(plot_error)?;
        root.present().map_err(plot_error)?;
    }
    crate::plot::write_png(path, &buffer, w, h)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_map_ends() {
        assert_eq!(colour(0.0), RGBColor(68, 1, 84));
        assert_eq!(colour(1.0), RGBColor(253, 231, 37));
    }
}
