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

use crate::neighbour::{NeighbourList, split_entry};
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
    fn full_row(&self, i: usize, es: &[u32], positions: &[Vector<D>], shifts: &[Vector<D>]) -> T {
        let xi = positions[i];
        let mut acc = T::zero();
        for &e in es {
            let (j, s) = split_entry::<D>(e);
            let d = (xi - positions[j]) + shifts[s];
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

/// A pair term as a type rather than a closure: the pair loop calls its methods inlined
/// (a closure's body handed to the loop was left as a call per entry), and a half-list pair
/// is evaluated once for both of its particles, sharing the pair's kernel and common
/// factors between them.
pub trait PairTerm<const D: usize>: Sync {
    /// What a particle's row accumulates.
    type Value: PairSum;

    /// The contribution of `j` to `i` (`d = x_i - x_j` with the entry's image shift,
    /// `r2 = |d|^2`): what a full-list entry adds to its row.
    fn term(&self, i: usize, j: usize, d: &Vector<D>, r2: f64) -> Self::Value;

    /// `(term(i, j, d, r2), term(j, i, -d, r2))`, bit for bit: what a half-list pair adds to
    /// its two rows. An implementation shares the pair's work between the two ends.
    #[inline(always)]
    fn both(&self, i: usize, j: usize, d: &Vector<D>, r2: f64) -> (Self::Value, Self::Value) {
        (self.term(i, j, d, r2), self.term(j, i, &(-d), r2))
    }

    /// The part of a pair's value that depends on `r2` alone (a kernel's `w'(r)/r`), which
    /// the half-list loop computes for a block of pairs before their
    /// [`both_radial`](Self::both_radial) (independent square roots side by side, not one
    /// in each pair's chain of dependent operations). Unused by default.
    #[inline(always)]
    fn radial(&self, _r2: f64) -> f64 {
        0.0
    }

    /// [`both`](Self::both) given `radial(r2)`, bit for bit the same.
    #[inline(always)]
    fn both_radial(&self, i: usize, j: usize, d: &Vector<D>, r2: f64, _radial: f64) -> (Self::Value, Self::Value) {
        self.both(i, j, d, r2)
    }
}

/// Half-list pairs per block of [`TypedTermSum`]'s rows.
const TERM_BLOCK: usize = 8;

/// [`sum_pair_term`] as a [`RowSum`].
struct TypedTermSum<'p, P>(&'p P);

impl<const D: usize, P: PairTerm<D>> RowSum<D, &mut [P::Value]> for TypedTermSum<'_, P> {
    type Row = P::Value;

    #[inline(always)]
    fn full_row(&self, i: usize, es: &[u32], positions: &[Vector<D>], shifts: &[Vector<D>]) -> P::Value {
        let xi = positions[i];
        let mut acc = P::Value::zero();
        for &e in es {
            let (j, s) = split_entry::<D>(e);
            let d = (xi - positions[j]) + shifts[s];
            let r2 = d.norm_squared();
            acc += self.0.term(i, j, &d, r2);
        }
        acc
    }

    #[inline(always)]
    fn half_row(&self) -> P::Value {
        P::Value::zero()
    }

    #[inline(always)]
    fn half_pair(
        &self,
        i: usize,
        j: usize,
        slot_j: usize,
        d: &Vector<D>,
        r2: f64,
        row: &mut P::Value,
        out: &mut Vec<P::Value>,
    ) {
        let (to_i, to_j) = self.0.both(i, j, d, r2);
        *row += to_i;
        out[slot_j] += to_j;
    }

    #[inline(always)]
    fn half_finish(&self, slot_i: usize, row: P::Value, out: &mut Vec<P::Value>) {
        out[slot_i] += row;
    }

    /// The row's pairs in blocks of [`TERM_BLOCK`] (the last one partial): the block's
    /// displacements, `r^2` and [`PairTerm::radial`] first, then each pair's values added in
    /// entry order, as [`half_pair`](RowSum::half_pair) adds them (the same arithmetic, so
    /// the same bits).
    #[inline(always)]
    fn half_pairs(
        &self,
        i: usize,
        es: &[u32],
        positions: &[Vector<D>],
        shifts: &[Vector<D>],
        slot: impl Fn(usize) -> usize,
        row: &mut P::Value,
        out: &mut Vec<P::Value>,
    ) {
        let xi = positions[i];
        // Every block the same way, the last, partial one with its unused lanes at r2 = 0.
        for eb in es.chunks(TERM_BLOCK) {
            let mut d = [Vector::<D>::zeros(); TERM_BLOCK];
            let mut r2 = [0.0f64; TERM_BLOCK];
            let mut radial = [0.0f64; TERM_BLOCK];
            let mut js = [0usize; TERM_BLOCK];
            for (l, &e) in eb.iter().enumerate().take(TERM_BLOCK) {
                let (j, s) = split_entry::<D>(e);
                js[l] = j;
                d[l] = (xi - positions[j]) + shifts[s];
                r2[l] = d[l].norm_squared();
            }
            for l in 0..TERM_BLOCK {
                radial[l] = self.0.radial(r2[l]);
            }
            for (l, &j) in js.iter().enumerate().take(eb.len()) {
                let (to_i, to_j) = self.0.both_radial(i, j, &d[l], r2[l], radial[l]);
                *row += to_i;
                out[slot(j)] += to_j;
            }
        }
    }
}

/// [`sum_pair_terms`] for a [`PairTerm`]: the same loops, order and bits as
/// `sum_pair_terms(list, positions, |i, j, d, r2| term.term(i, j, d, r2), out)` (given that
/// [`PairTerm::both`] is the two ends' terms bit for bit), with each half-list pair
/// evaluated once for both ends.
pub fn sum_pair_term<const D: usize, P: PairTerm<D>>(
    list: &NeighbourList<D>,
    positions: &[Vector<D>],
    term: &P,
    out: &mut [P::Value],
) {
    run_rows(list, positions, &TypedTermSum(term), out);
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

    /// An asymmetric term with a square root, sharing its kernel between the two ends.
    #[derive(Clone, Copy)]
    struct Shared<'a> {
        weights: &'a [f64],
    }

    impl PairTerm<2> for Shared<'_> {
        type Value = VectorScalar<2>;
        fn term(&self, i: usize, j: usize, d: &Vector<2>, r2: f64) -> VectorScalar<2> {
            self.both_radial(i, j, d, r2, self.radial(r2)).0
        }
        fn radial(&self, r2: f64) -> f64 {
            (4.0 - r2).max(0.0) * r2.sqrt()
        }
        fn both_radial(&self, i: usize, j: usize, d: &Vector<2>, _r2: f64, w: f64) -> (Self::Value, Self::Value) {
            let end = |i: usize, j: usize, d: Vector<2>| VectorScalar {
                vector: d * (w * self.weights[j]),
                scalar: w * (self.weights[i] - self.weights[j]),
            };
            (end(i, j, *d), end(j, i, -d))
        }
    }

    /// `sum_pair_term` gives `sum_pair_terms`'s bits (each end on its own, through a closure)
    /// on full and half lists, on 1, 2 and 3 threads, for rows of every length.
    #[test]
    fn typed_terms_are_the_bits_of_the_closure_sums() -> crate::Result<()> {
        let bx = SimulationBox::<2>::periodic(Vector::<2>::new(10.0, 10.0))?;
        let positions = cloud(600, 9);
        let mut rng = Rng::new(3);
        let weights: Vec<f64> = (0..positions.len()).map(|_| 0.5 + rng.uniform()).collect();
        let shared = Shared { weights: &weights };
        for kind in [ListKind::Full, ListKind::Half] {
            let mut list = NeighbourList::<2>::new(2.0, 0.2, kind, None)?;
            list.ensure(&positions, &bx)?;
            let mut reference = vec![VectorScalar::<2>::zero(); positions.len()];
            sum_pair_terms(&list, &positions, |i, j, d, r2| shared.term(i, j, d, r2), &mut reference);
            for threads in [1, 2, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map_err(|e| crate::CoreError::invalid("threads", e.to_string()))?;
                let mut typed = vec![VectorScalar::<2>::zero(); positions.len()];
                pool.install(|| sum_pair_term(&list, &positions, &shared, &mut typed));
                let bits = |v: &[VectorScalar<2>]| {
                    v.iter()
                        .flat_map(|x| [x.vector[0].to_bits(), x.vector[1].to_bits(), x.scalar.to_bits()])
                        .collect::<Vec<_>>()
                };
                assert_eq!(bits(&typed), bits(&reference), "{kind:?}, {threads} threads");
            }
        }
        Ok(())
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
