//! Initial configurations: lattices and seeded Maxwell-Boltzmann velocities.

use crate::error::{CoreError, Result};
use crate::rng::Rng;
use crate::vector::Vector;
use serde::{Deserialize, Serialize};

/// A lattice kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LatticeKind {
    /// Square (2D), simple cubic (3D) or evenly spaced (1D).
    Square,
    /// Triangular (2D only): rows offset by half a spacing, row distance `a sqrt(3)/2`.
    Triangular,
}

/// A lattice block of `cells` sites per axis at `number_density`, its first site at
/// `origin + a/2` (square) so that a periodic block tiles its own box seamlessly.
#[derive(Clone, Debug, PartialEq)]
pub struct Lattice<const D: usize> {
    /// The kind.
    pub kind: LatticeKind,
    /// Sites per axis.
    pub cells: [usize; D],
    /// Sites per unit volume.
    pub number_density: f64,
    /// Lower corner of the block.
    pub origin: Vector<D>,
}

impl<const D: usize> Lattice<D> {
    /// Validates the lattice parameters.
    pub fn new(kind: LatticeKind, cells: [usize; D], number_density: f64, origin: Vector<D>) -> Result<Self> {
        if kind == LatticeKind::Triangular && D != 2 {
            return Err(CoreError::invalid("lattice.kind", format!("square in {D}D (triangular is 2D only)")));
        }
        if !(number_density.is_finite() && number_density > 0.0) {
            return Err(CoreError::invalid(
                "lattice.number_density",
                format!("a finite density > 0, got {number_density}"),
            ));
        }
        if let Some(a) = cells.iter().position(|&c| c == 0) {
            return Err(CoreError::invalid(format!("lattice.cells[{a}]"), "at least 1 site per axis, got 0"));
        }
        if checked_site_count(&cells).is_none() {
            return Err(CoreError::invalid(
                "lattice.cells",
                format!("a lattice of at most {} sites, got {cells:?} (their product overflows)", usize::MAX),
            ));
        }
        if kind == LatticeKind::Triangular && cells[1] % 2 == 1 {
            return Err(CoreError::invalid(
                "lattice.cells[1]",
                format!("an even number of rows for a triangular lattice (so it tiles periodically), got {}", cells[1]),
            ));
        }
        Ok(Self { kind, cells, number_density, origin })
    }

    /// Cells per axis for about `count` sites in a block as close to a cube as the kind allows.
    pub fn cells_for_count(kind: LatticeKind, count: usize) -> Result<[usize; D]> {
        if count == 0 {
            return Err(CoreError::invalid("n", "at least one particle, got 0"));
        }
        let mut cells = [1usize; D];
        match kind {
            LatticeKind::Triangular => {
                // Rows are sqrt(3)/2 apart, so sqrt(3)/2 ny = nx makes the box square.
                let ny = (2.0 * ((count as f64 * 3f64.sqrt() / 2.0).sqrt() / 2.0).round()).max(2.0) as usize;
                let nx = ((count as f64 / ny as f64).round() as usize).max(1);
                cells[0] = nx;
                if D > 1 {
                    cells[1] = ny;
                }
            }
            LatticeKind::Square => {
                let side = (count as f64).powf(1.0 / D as f64).round().max(1.0) as usize;
                cells = [side; D];
                let rest: usize = cells[1..].iter().product();
                cells[0] = ((count as f64 / rest as f64).round() as usize).max(1);
            }
        }
        Ok(cells)
    }

    /// The nearest-neighbour spacing.
    pub fn spacing(&self) -> f64 {
        match self.kind {
            LatticeKind::Square => self.number_density.powf(-1.0 / D as f64),
            LatticeKind::Triangular => (2.0 / (3f64.sqrt() * self.number_density)).sqrt(),
        }
    }

    /// The edge lengths of the block, which tile periodically.
    pub fn extent(&self) -> Vector<D> {
        let a = self.spacing();
        Vector::<D>::from_fn(|axis, _| {
            let pitch = if self.kind == LatticeKind::Triangular && axis == 1 { a * 3f64.sqrt() / 2.0 } else { a };
            pitch * self.cells[axis] as f64
        })
    }

    /// Number of sites (their product fits a usize: [`Lattice::new`] checks it).
    pub fn len(&self) -> usize {
        checked_site_count(&self.cells).unwrap_or(usize::MAX)
    }

    /// Whether the lattice has no sites (never, once validated).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The site positions, x fastest.
    pub fn positions(&self) -> Vec<Vector<D>> {
        let a = self.spacing();
        let row = a * 3f64.sqrt() / 2.0;
        let mut out = Vec::with_capacity(self.len());
        for linear in 0..self.len() {
            let mut rest = linear;
            let mut idx = [0usize; D];
            for axis in 0..D {
                idx[axis] = rest % self.cells[axis];
                rest /= self.cells[axis];
            }
            let x = Vector::<D>::from_fn(|axis, _| match self.kind {
                LatticeKind::Square => (idx[axis] as f64 + 0.5) * a,
                LatticeKind::Triangular => {
                    if axis == 0 {
                        (idx[0] as f64 + 0.25 + 0.5 * (idx[1] % 2) as f64) * a
                    } else {
                        (idx[1] as f64 + 0.5) * row
                    }
                }
            });
            out.push(self.origin + x);
        }
        out
    }
}

/// The number of sites of a block of `cells` per axis, `None` where the product overflows.
pub fn checked_site_count(cells: &[usize]) -> Option<usize> {
    cells.iter().try_fold(1usize, |n, &c| n.checked_mul(c))
}

/// Seeded Gaussian velocities at kinetic temperature `temperature` (k = 1, `D` degrees of
/// freedom per particle), with zero total momentum and rescaled so the temperature is
/// exactly the one asked for.
pub fn thermal_velocities<const D: usize>(masses: &[f64], temperature: f64, seed: u64) -> Result<Vec<Vector<D>>> {
    if !(temperature.is_finite() && temperature >= 0.0) {
        return Err(CoreError::invalid("temperature", format!("a finite temperature >= 0, got {temperature}")));
    }
    let n = masses.len();
    if temperature == 0.0 || n < 2 {
        return Ok(vec![Vector::<D>::zeros(); n]);
    }
    let mut rng = Rng::new(seed);
    let mut v: Vec<Vector<D>> =
        masses.iter().map(|m| Vector::<D>::from_fn(|_, _| rng.normal() * (temperature / m).sqrt())).collect();
    let total_mass: f64 = masses.iter().sum();
    let p = v.iter().zip(masses).fold(Vector::<D>::zeros(), |p, (v, m)| p + *v * *m);
    let vcm = p / total_mass;
    for vi in &mut v {
        *vi -= vcm;
    }
    let twice_ke: f64 = v.iter().zip(masses).map(|(v, m)| m * v.norm_squared()).sum();
    let measured = twice_ke / (D as f64 * n as f64);
    let scale = (temperature / measured).sqrt();
    for vi in &mut v {
        *vi *= scale;
    }
    // A temperature near the largest double overflows m v^2 (and the rescaling would then
    // silently give zero velocities): refuse it rather than run nonsense.
    let finite = measured.is_finite()
        && scale.is_finite()
        && v.iter().zip(masses).all(|(v, m)| v.iter().all(|c| c.is_finite()) && (m * v.norm_squared()).is_finite());
    if !finite {
        return Err(CoreError::invalid(
            "temperature",
            format!(
                "a temperature whose kinetic energy a double can hold for these {n} particles, got {temperature:e} (their sum of m v^2 overflows)"
            ),
        ));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangular_density_is_exact() {
        let lat = Lattice::<2>::new(LatticeKind::Triangular, [10, 12], 1.0, Vector::<2>::zeros()).expect("valid");
        let e = lat.extent();
        assert!((lat.len() as f64 / (e[0] * e[1]) - 1.0).abs() < 1e-14);
    }

    #[test]
    fn velocities_have_zero_momentum_and_exact_temperature() {
        let masses = vec![0.7; 500];
        let v = thermal_velocities::<2>(&masses, 0.3, 9).expect("valid");
        let p = v.iter().fold(Vector::<2>::zeros(), |p, v| p + *v * 0.7);
        assert!(p.norm() < 1e-12);
        let t: f64 = v.iter().map(|v| 0.7 * v.norm_squared()).sum::<f64>() / (2.0 * 500.0);
        assert!((t - 0.3).abs() < 1e-14);
    }

    #[test]
    fn count_picks_near_square() {
        let c = Lattice::<2>::cells_for_count(LatticeKind::Triangular, 20_000).expect("valid");
        assert_eq!(c[1] % 2, 0);
        let n = c[0] * c[1];
        assert!((n as f64 - 20_000.0).abs() / 20_000.0 < 0.02, "{c:?}");
    }
}
