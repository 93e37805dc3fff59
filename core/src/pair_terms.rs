//! Generic pair loops for pair terms that are more than a scalar times `x_i - x_j`:
//! tensors (velocity gradients), a vector and a scalar at once (an acceleration and an
//! energy rate), stresses contracted with the kernel gradient, heat fluxes.
//!
//! The loops are those of [`crate::pairs`] (its one driver): with a full list each particle's row is summed
//! on its own, in list order, in parallel over a fixed split of particles (never dependent on
//! the number of threads), so the result is the same bits on any number of threads; with a
//! half list each pair is evaluated both ways, in parallel over slabs of cell layers added in
//! a fixed order (the same bits on any number of threads too). The closure receives
//! `i`, `j`, the displacement `d = x_i - x_j` (with the list's periodic image shift) and
//! `r^2 = |d|^2`, and returns the contribution of `j` to `i`.

use crate::neighbour::NeighbourList;
use crate::pairs::{RowSum, run_rows};
use crate::vector::Vector;
use std::ops::AddAssign;

/// A `D x D` matrix (velocity gradients, stresses).
pub type Matrix<const D: usize> = nalgebra::SMatrix<f64, D, D>;

/// A value a pair loop can accumulate: zero, addition in a fixed order.
pub trait PairSum: Copy + Send + Sync + AddAssign + 'static {
    /// The additive identity.
    fn zero() -> Self;
}

impl PairSum for f64 {
    #[inline(always)]
    fn zero() -> Self {
        0.0
    }
}

impl<const R: usize, const C: usize> PairSum for nalgebra::SMatrix<f64, R, C> {
    #[inline(always)]
    fn zero() -> Self {
        Self::zeros()
    }
}

/// A vector and a scalar summed together (e.g. an acceleration and an energy rate), so that
/// one pass over the list yields both.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VectorScalar<const D: usize> {
    /// The vector part.
    pub vector: Vector<D>,
    /// The scalar part.
    pub scalar: f64,
}

impl<const D: usize> AddAssign for VectorScalar<D> {
    #[inline(always)]
    fn add_assign(&mut self, other: Self) {
        self.vector += other.vector;
        self.scalar += other.scalar;
    }
}

impl<const D: usize> PairSum for VectorScalar<D> {
    #[inline(always)]
    fn zero() -> Self {
        Self { vector: Vector::<D>::zeros(), scalar: 0.0 }
    }
}

/// [`sum_pair_terms`] as a [`RowSum`].
struct TermSum<F>(F);

impl<const D: usize, T, F> RowSum<D, &mut [T]> for TermSum<F>
where
    T: PairSum,
    F: Fn(usize, usize, &Vector<D>, f64) -> T + Sync,
{
    type Row = T;

    #[inline(always)]
    fn full_row(&self, i: usize, js: &[u32], ss: &[u8], positions: &[Vector<D>], shifts: &[Vector<D>]) -> T {
        let xi = positions[i];
        let mut acc = T::zero();
        for (&j, &s) in js.iter().zip(ss) {
            let j = j as usize;
            let d = (xi - positions[j]) + shifts[s as usize];
            let r2 = d.norm_squared();
            acc += (self.0)(i, j, &d, r2);
        }
        acc
    }

    #[inline(always)]
    fn half_row(&self) -> T {
        T::zero()
    }

    #[inline(always)]
    fn half_pair(&self, i: usize, j: usize, slot_j: usize, d: &Vector<D>, r2: f64, row: &mut T, out: &mut Vec<T>) {
        *row += (self.0)(i, j, d, r2);
        out[slot_j] += (self.0)(j, i, &(-d), r2);
    }

    #[inline(always)]
    fn half_finish(&self, slot_i: usize, row: T, out: &mut Vec<T>) {
        out[slot_i] += row;
    }
}

/// `out[i] = sum_j term(i, j, d_ij, r_ij^2)` over the list, `d_ij = x_i - x_j` with the
/// entry's image shift. Nothing is added for `i` itself. With a half list each stored pair
/// is evaluated both ways (`term(i, j, d, r2)` to `i`, `term(j, i, -d, r2)` to `j`).
pub fn sum_pair_terms<const D: usize, T, F>(list: &NeighbourList<D>, positions: &[Vector<D>], term: F, out: &mut [T])
where
    T: PairSum,
    F: Fn(usize, usize, &Vector<D>, f64) -> T + Sync,
{
    run_rows(list, positions, &TermSum(term), out);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::SimulationBox;
    use crate::neighbour::ListKind;
    use crate::rng::Rng;

    fn cloud(n: usize, seed: u64) -> Vec<Vector<2>> {
        let mut rng = Rng::new(seed);
        (0..n).map(|_| Vector::<2>::new(10.0 * rng.uniform(), 10.0 * rng.uniform())).collect()
    }

    #[test]
    fn full_and_half_lists_agree_and_threads_do_not_matter() -> crate::Result<()> {
        let bx = SimulationBox::<2>::periodic(Vector::<2>::new(10.0, 10.0))?;
        let positions = cloud(300, 7);
        let mut full = NeighbourList::<2>::new(2.0, 0.2, ListKind::Full, None)?;
        let mut half = NeighbourList::<2>::new(2.0, 0.2, ListKind::Half, None)?;
        full.ensure(&positions, &bx)?;
        half.ensure(&positions, &bx)?;
        // An asymmetric tensor term: (x_i - x_j) (x) (x_i - x_j) weighted by (1 + i) within range.
        let term = |i: usize, _j: usize, d: &Vector<2>, r2: f64| {
            let w = if r2 < 4.0 { (4.0 - r2) * (1.0 + i as f64) } else { 0.0 };
            VectorScalar { vector: *d * w, scalar: w }
        };
        let mut a = vec![VectorScalar::<2>::zero(); positions.len()];
        let mut b = a.clone();
        sum_pair_terms(&full, &positions, term, &mut a);
        sum_pair_terms(&half, &positions, term, &mut b);
        for (x, y) in a.iter().zip(&b) {
            assert!((x.scalar - y.scalar).abs() < 1e-9 * (1.0 + x.scalar.abs()));
            assert!((x.vector - y.vector).norm() < 1e-9 * (1.0 + x.vector.norm()));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .map_err(|e| crate::CoreError::invalid("threads", e.to_string()))?;
        let mut c = vec![VectorScalar::<2>::zero(); positions.len()];
        pool.install(|| sum_pair_terms(&full, &positions, term, &mut c));
        assert_eq!(a, c);
        Ok(())
    }
}
