//! Smooth-particle fields on a regular mesh (seed talk, section 2.3):
//!
//! ```text
//! rho_R = sum_J m_J w(|R - x_J|),    f_R = sum_J f_J m_J w(|R - x_J|) / rho_R
//! ```
//!
//! `f_R` is exact for a constant `f`. The fields are the density, each velocity component
//! and the specific energy (`state.specific_energy`, e.g. the continuum engine's `e`, or
//! the temperature where `e = c_v T`). Nodes sit at cell centres,
//! `R = lower + (k + 1/2) * lengths / counts`; periodic axes use the minimum image. A node
//! with no particle within the kernel's support has `rho_R = 0` and `f_R = NaN`.
//!
//! Particles are scattered to the nodes within the support in particle order, serially, so
//! the result does not depend on the number of threads.

use crate::error::{CoreError, Result};
use crate::geometry::SimulationBox;
use crate::kernel::WeightFunction;
use crate::state::ParticleState;
use crate::vector::Vector;

/// Field values on a regular mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldGrid<const D: usize> {
    /// Nodes per axis.
    pub counts: [usize; D],
    /// The box's lower corner.
    pub lower: Vector<D>,
    /// Node spacing per axis.
    pub spacing: Vector<D>,
    /// Field names, in the order of `values`: `rho`, `vx` (`vy`, `vz`), `e`.
    pub names: Vec<String>,
    /// `values[f][node]`, nodes in row-major order with axis 0 fastest.
    pub values: Vec<Vec<f64>>,
}

impl<const D: usize> FieldGrid<D> {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.counts.iter().product()
    }

    /// Whether there are no nodes.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The node at flat index `k`: its multi-index.
    pub fn index_of(&self, mut k: usize) -> [usize; D] {
        let mut idx = [0; D];
        for a in 0..D {
            idx[a] = k % self.counts[a];
            k /= self.counts[a];
        }
        idx
    }

    /// The position of node `idx`.
    pub fn position(&self, idx: &[usize; D]) -> Vector<D> {
        Vector::<D>::from_fn(|a, _| self.lower[a] + (idx[a] as f64 + 0.5) * self.spacing[a])
    }

    /// The values of the field called `name`.
    pub fn field(&self, name: &str) -> Result<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|k| self.values[k].as_slice())
            .ok_or_else(|| CoreError::invalid("--field", format!("one of {}, got {name:?}", self.names.join(", "))))
    }

    /// The grid as CSV: node coordinates (`x`, `y`, `z`), then every field, one node a line.
    pub fn to_csv(&self) -> String {
        let axes = ["x", "y", "z"];
        let mut header: Vec<String> = axes[..D].iter().map(|s| (*s).to_string()).collect();
        header.extend(self.names.iter().cloned());
        let mut out = header.join(",");
        out.push('\n');
        for k in 0..self.len() {
            let r = self.position(&self.index_of(k));
            let mut cols: Vec<String> = (0..D).map(|a| format!("{:?}", r[a])).collect();
            cols.extend(self.values.iter().map(|f| format!("{:?}", f[k])));
            out.push_str(&cols.join(","));
            out.push('\n');
        }
        out
    }
}

/// Smooth-particle averages of `state` on a mesh of `counts` nodes over `bx`.
pub fn smooth_fields<const D: usize, K: WeightFunction>(
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
    kernel: &K,
    counts: [usize; D],
) -> Result<FieldGrid<D>> {
    for (a, &c) in counts.iter().enumerate() {
        if c == 0 {
            return Err(CoreError::invalid(format!("grid[{a}]"), "at least 1 node per axis, got 0"));
        }
    }
    let lengths = *bx.lengths();
    let lower = *bx.lower();
    let spacing = Vector::<D>::from_fn(|a, _| lengths[a] / counts[a] as f64);
    let mut names = vec!["rho".to_string()];
    for a in ["vx", "vy", "vz"].iter().take(D) {
        names.push((*a).to_string());
    }
    names.push("e".to_string());
    let nodes: usize = counts.iter().product();
    let n_fields = names.len();
    let mut sums = vec![vec![0.0; nodes]; n_fields];
    let support = kernel.h();
    let has_energy = state.specific_energy.len() == state.len();
    for i in 0..state.len() {
        let x = state.positions[i];
        let m = state.masses[i];
        // Node ranges per axis: every node within the support, wrapped on periodic axes.
        let mut ranges: [(i64, i64); D] = [(0, 0); D];
        for a in 0..D {
            let c = counts[a] as i64;
            let lo = ((x[a] - support - lower[a]) / spacing[a] - 0.5).floor() as i64;
            let hi = ((x[a] + support - lower[a]) / spacing[a] - 0.5).ceil() as i64;
            ranges[a] = if bx.is_periodic(a) {
                if hi - lo + 1 >= c { (0, c - 1) } else { (lo, hi) }
            } else {
                (lo.max(0), hi.min(c - 1))
            };
        }
        if ranges.iter().any(|(lo, hi)| hi < lo) {
            continue;
        }
        let mut idx: [i64; D] = std::array::from_fn(|a| ranges[a].0);
        loop {
            let mut flat = 0usize;
            let mut stride = 1usize;
            let mut node = [0usize; D];
            for a in 0..D {
                let c = counts[a] as i64;
                let k = idx[a].rem_euclid(c) as usize;
                node[a] = k;
                flat += k * stride;
                stride *= counts[a];
            }
            let r = Vector::<D>::from_fn(|a, _| lower[a] + (node[a] as f64 + 0.5) * spacing[a]);
            let d = bx.displacement(&r, &x);
            let mw = m * kernel.value_r2(d.norm_squared());
            if mw != 0.0 {
                sums[0][flat] += mw;
                for a in 0..D {
                    sums[1 + a][flat] += mw * state.velocities[i][a];
                }
                if has_energy {
                    sums[1 + D][flat] += mw * state.specific_energy[i];
                }
            }
            // Next multi-index.
            let mut a = 0;
            loop {
                if a == D {
                    break;
                }
                idx[a] += 1;
                if idx[a] <= ranges[a].1 {
                    break;
                }
                idx[a] = ranges[a].0;
                a += 1;
            }
            if a == D {
                break;
            }
        }
    }
    let (rho, rest) = sums.split_at_mut(1);
    for f in rest.iter_mut() {
        for (v, r) in f.iter_mut().zip(&rho[0]) {
            *v = if *r > 0.0 { *v / *r } else { f64::NAN };
        }
    }
    Ok(FieldGrid { counts, lower, spacing, names, values: sums })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Boundary;
    use crate::kernel::Lucy;
    use crate::lattice::{Lattice, LatticeKind};

    #[test]
    fn lattice_density_and_constant_fields_are_reproduced() -> Result<()> {
        let lattice = Lattice::<2>::new(LatticeKind::Square, [20, 20], 1.0, Vector::<2>::zeros())?;
        let bx = SimulationBox::<2>::periodic(lattice.extent())?;
        let n = lattice.len();
        let mut state = ParticleState::new(lattice.positions(), vec![1.0; n])?;
        for v in &mut state.velocities {
            *v = Vector::<2>::new(0.3, -0.2);
        }
        state.specific_energy.fill(1.5);
        let kernel = Lucy::new(2, 3.0)?;
        let grid = smooth_fields(&state, &bx, &kernel, [10, 7])?;
        assert_eq!(grid.len(), 70);
        for k in 0..grid.len() {
            // Off-lattice nodes: the average density is 1 within the seed's ~0.2-0.3%.
            assert!((grid.values[0][k] - 1.0).abs() < 5e-3, "rho {}", grid.values[0][k]);
            assert!((grid.values[1][k] - 0.3).abs() < 1e-12);
            assert!((grid.values[2][k] + 0.2).abs() < 1e-12);
            assert!((grid.values[3][k] - 1.5).abs() < 1e-12);
        }
        let csv = grid.to_csv();
        assert!(csv.starts_with("x,y,rho,vx,vy,e\n"));
        assert_eq!(csv.lines().count(), 71);
        assert!(grid.field("T").is_err());
        Ok(())
    }

    #[test]
    fn linear_field_in_the_interior_and_empty_nodes_are_nan() -> Result<()> {
        let lattice = Lattice::<2>::new(LatticeKind::Square, [30, 10], 1.0, Vector::<2>::zeros())?;
        let bx = SimulationBox::<2>::new(
            Vector::<2>::zeros(),
            Vector::<2>::new(60.0, 10.0),
            [Boundary::Open, Boundary::Periodic],
        )?;
        let n = lattice.len();
        let mut state = ParticleState::new(lattice.positions(), vec![1.0; n])?;
        for (v, x) in state.velocities.iter_mut().zip(&state.positions) {
            v[0] = 0.1 * x[0];
        }
        let grid = smooth_fields(&state, &bx, &Lucy::new(2, 3.0)?, [60, 2])?;
        // Node x = 15.5: deep inside the block, a linear field is reproduced closely.
        let k = 15;
        assert!((grid.values[1][k] - 0.1 * 15.5).abs() < 2e-3, "vx {}", grid.values[1][k]);
        // Node x = 50.5: no particle within h.
        assert_eq!(grid.values[0][50], 0.0);
        assert!(grid.values[1][50].is_nan());
        Ok(())
    }
}
