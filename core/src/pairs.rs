//! Pair loops over a neighbour list: the one place where both engines' hot loops live.
//!
//! An engine supplies only the scalar of a pair (a closure of `i`, `j` and `r^2`); the loop,
//! its order and its parallel split are shared, which is what makes SPAM and MD
//! accumulate their forces in the same order and so lets the Lucy twin agree bit for bit.
//! With a full list every particle's sum is independent, so the loops run in parallel and
//! still give the same bits on any number of threads; with a half list they run serially.
//!
//! Every pair sum (these and [`crate::pair_terms`]) is one [`RowSum`] run by one driver,
//! [`run_rows`], which owns the full/half skeleton: the parallel split of a full list, the
//! serial row order and the Newton's-third-law scatter of a half list.
//!
//! A particle's neighbours are summed in [`LANES`] interleaved partial sums, combined in a
//! fixed order at the end: independent chains the processor can overlap and the compiler
//! can put in vector registers, with a summation order that is still fixed.

use crate::neighbour::{ListKind, NeighbourList};
use crate::pair_terms::PairSum;
use crate::vector::Vector;
use rayon::prelude::*;

const CHUNK: usize = 256;

/// Partial sums per particle row.
pub const LANES: usize = 4;

/// Per-particle outputs of a pair sum: one slice, or several side by side (a force and a
/// virial), which the driver splits into disjoint pieces for the parallel rows.
pub(crate) trait Outputs: Send + Sized {
    /// What one particle's row writes.
    type Value: Copy;
    /// Particles covered.
    fn count(&self) -> usize;
    /// Pieces of `size` particles (the last may be shorter), in order.
    fn pieces(self, size: usize) -> impl IndexedParallelIterator<Item = Self>;
    /// Writes particle `k`'s value.
    fn set(&mut self, k: usize, value: Self::Value);
    /// Sets every value to zero (before a half list's scatter).
    fn clear(&mut self);
}

impl<T: PairSum> Outputs for &mut [T] {
    type Value = T;
    #[inline(always)]
    fn count(&self) -> usize {
        self.len()
    }
    fn pieces(self, size: usize) -> impl IndexedParallelIterator<Item = Self> {
        self.par_chunks_mut(size)
    }
    #[inline(always)]
    fn set(&mut self, k: usize, value: T) {
        self[k] = value;
    }
    fn clear(&mut self) {
        self.fill(T::zero());
    }
}

impl<A: Outputs, B: Outputs> Outputs for (A, B) {
    type Value = (A::Value, B::Value);
    #[inline(always)]
    fn count(&self) -> usize {
        self.0.count().min(self.1.count())
    }
    fn pieces(self, size: usize) -> impl IndexedParallelIterator<Item = Self> {
        self.0.pieces(size).zip(self.1.pieces(size))
    }
    #[inline(always)]
    fn set(&mut self, k: usize, value: Self::Value) {
        self.0.set(k, value.0);
        self.1.set(k, value.1);
    }
    fn clear(&mut self) {
        self.0.clear();
        self.1.clear();
    }
}

/// One pair sum: what a full-list row computes, and what a half-list pair adds to its row
/// and scatters to its partner. [`run_rows`] supplies the loops.
pub(crate) trait RowSum<const D: usize, O: Outputs>: Sync {
    /// A half-list row's running sum for its own particle.
    type Row;

    /// Particle `i`'s whole sum over its full-list entries (`js`, with image shifts `ss`).
    fn full_row(&self, i: usize, js: &[u32], ss: &[u8], positions: &[Vector<D>], shifts: &[Vector<D>]) -> O::Value;

    /// An empty half-list row.
    fn half_row(&self) -> Self::Row;

    /// The half-list pair `(i, j)`, `d = x_i - x_j` with its shift, `r2 = |d|^2`: adds the
    /// contribution to `i` into `row` and scatters the one to `j` into `out`.
    fn half_pair(&self, i: usize, j: usize, d: &Vector<D>, r2: f64, row: &mut Self::Row, out: &mut O);

    /// Adds a finished half-list row into particle `i`'s output.
    fn half_finish(&self, i: usize, row: Self::Row, out: &mut O);
}

/// The one full/half pair-loop driver. A full list: each particle's row on its own, in
/// parallel over a fixed split of particles (never dependent on the number of threads). A
/// half list: zero the outputs, then the rows serially in particle order, each pair
/// evaluated once and scattered.
#[inline(always)]
pub(crate) fn run_rows<const D: usize, O: Outputs, R: RowSum<D, O>>(
    list: &NeighbourList<D>,
    positions: &[Vector<D>],
    sum: &R,
    mut out: O,
) {
    let shifts = list.shift_table();
    match list.kind() {
        ListKind::Full => {
            out.pieces(CHUNK).enumerate().for_each(|(chunk, mut piece)| {
                let first = chunk * CHUNK;
                for k in 0..piece.count() {
                    let i = first + k;
                    let (js, ss) = list.entries(i);
                    piece.set(k, sum.full_row(i, js, ss, positions, shifts));
                }
            });
        }
        ListKind::Half => {
            out.clear();
            for i in 0..positions.len() {
                let xi = positions[i];
                let (js, ss) = list.entries(i);
                let mut row = sum.half_row();
                for (&j, &s) in js.iter().zip(ss) {
                    let j = j as usize;
                    let d = (xi - positions[j]) + shifts[s as usize];
                    let r2 = d.norm_squared();
                    sum.half_pair(i, j, &d, r2, &mut row, &mut out);
                }
                sum.half_finish(i, row, &mut out);
            }
        }
    }
}

#[inline(always)]
fn combine(lanes: &[f64; LANES]) -> f64 {
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}

/// Displacements `x_i - x_j + shift` of [`LANES`] entries, structure-of-arrays across the
/// lanes, one operation at a time (so the compiler can put the lanes in one vector register:
/// one vsqrtpd for four pairs), and their squared lengths.
#[inline(always)]
fn lane_block<const D: usize>(
    xi: &Vector<D>,
    jb: &[u32],
    sb: &[u8],
    positions: &[Vector<D>],
    shifts: &[Vector<D>],
) -> ([[f64; LANES]; D], [f64; LANES]) {
    let mut d = [[0.0f64; LANES]; D];
    for l in 0..LANES {
        let xj = positions[jb[l] as usize];
        let shift = shifts[sb[l] as usize];
        for a in 0..D {
            d[a][l] = (xi[a] - xj[a]) + shift[a];
        }
    }
    let mut r2 = [0.0f64; LANES];
    for a in 0..D {
        for l in 0..LANES {
            r2[l] += d[a][l] * d[a][l];
        }
    }
    (d, r2)
}

/// The displacement and squared length of one entry (the tail of a row after its blocks),
/// in the same arithmetic as [`lane_block`].
#[inline(always)]
fn single<const D: usize>(xi: &Vector<D>, xj: &Vector<D>, shift: &Vector<D>) -> ([f64; D], f64) {
    let mut d = [0.0f64; D];
    let mut r2 = 0.0;
    for a in 0..D {
        d[a] = (xi[a] - xj[a]) + shift[a];
    }
    for a in 0..D {
        r2 += d[a] * d[a];
    }
    (d, r2)
}

/// `sum_j s(i, j, r^2) (x_i - x_j)` and `sum_j s r^2` over one row of a list.
#[inline(always)]
fn vector_row<const D: usize, S>(
    i: usize,
    js: &[u32],
    ss: &[u8],
    positions: &[Vector<D>],
    shifts: &[Vector<D>],
    scalar: &S,
) -> (Vector<D>, f64)
where
    S: Fn(usize, usize, f64) -> f64,
{
    let xi = positions[i];
    let mut acc = [[0.0f64; LANES]; D];
    let mut vir = [0.0f64; LANES];
    let mut jc = js.chunks_exact(LANES);
    let mut sc = ss.chunks_exact(LANES);
    for (jb, sb) in (&mut jc).zip(&mut sc) {
        let (d, r2) = lane_block(&xi, jb, sb, positions, shifts);
        let mut f = [0.0f64; LANES];
        for l in 0..LANES {
            f[l] = scalar(i, jb[l] as usize, r2[l]);
        }
        for a in 0..D {
            for l in 0..LANES {
                acc[a][l] += f[l] * d[a][l];
            }
        }
        for l in 0..LANES {
            vir[l] += f[l] * r2[l];
        }
    }
    for (l, (&j, &s)) in jc.remainder().iter().zip(sc.remainder()).enumerate() {
        let j = j as usize;
        let (d, r2) = single(&xi, &positions[j], &shifts[s as usize]);
        let f = scalar(i, j, r2);
        for a in 0..D {
            acc[a][l] += f * d[a];
        }
        vir[l] += f * r2;
    }
    (Vector::<D>::from_fn(|a, _| combine(&acc[a])), combine(&vir))
}

/// `sum_j s(i, j, r^2)` over one row of a list.
#[inline(always)]
fn scalar_row<const D: usize, S>(
    i: usize,
    js: &[u32],
    ss: &[u8],
    positions: &[Vector<D>],
    shifts: &[Vector<D>],
    scalar: &S,
) -> f64
where
    S: Fn(usize, usize, f64) -> f64,
{
    let xi = positions[i];
    let mut acc = [0.0f64; LANES];
    let mut jc = js.chunks_exact(LANES);
    let mut sc = ss.chunks_exact(LANES);
    for (jb, sb) in (&mut jc).zip(&mut sc) {
        let (_, r2) = lane_block(&xi, jb, sb, positions, shifts);
        for l in 0..LANES {
            acc[l] += scalar(i, jb[l] as usize, r2[l]);
        }
    }
    for (l, (&j, &s)) in jc.remainder().iter().zip(sc.remainder()).enumerate() {
        let (_, r2) = single(&xi, &positions[j as usize], &shifts[s as usize]);
        acc[l] += scalar(i, j as usize, r2);
    }
    combine(&acc)
}

/// [`sum_pair_vectors`] as a [`RowSum`].
struct VectorSum<S>(S);

impl<'o, const D: usize, S> RowSum<D, (&'o mut [Vector<D>], &'o mut [f64])> for VectorSum<S>
where
    S: Fn(usize, usize, f64) -> f64 + Sync,
{
    type Row = (Vector<D>, f64);

    #[inline(always)]
    fn full_row(
        &self,
        i: usize,
        js: &[u32],
        ss: &[u8],
        positions: &[Vector<D>],
        shifts: &[Vector<D>],
    ) -> (Vector<D>, f64) {
        let (acc, vir) = vector_row(i, js, ss, positions, shifts, &self.0);
        (acc, 0.5 * vir)
    }

    #[inline(always)]
    fn half_row(&self) -> Self::Row {
        (Vector::<D>::zeros(), 0.0)
    }

    #[inline(always)]
    fn half_pair(
        &self,
        i: usize,
        j: usize,
        d: &Vector<D>,
        r2: f64,
        row: &mut Self::Row,
        out: &mut (&'o mut [Vector<D>], &'o mut [f64]),
    ) {
        let f = (self.0)(i, j, r2);
        row.0 += d * f;
        out.0[j] -= d * f;
        row.1 += f * r2;
        out.1[j] += 0.5 * f * r2;
    }

    #[inline(always)]
    fn half_finish(&self, i: usize, row: Self::Row, out: &mut (&'o mut [Vector<D>], &'o mut [f64])) {
        out.0[i] += row.0;
        out.1[i] += 0.5 * row.1;
    }
}

/// [`sum_pair_scalars`] as a [`RowSum`].
struct ScalarSum<S>(S);

impl<'o, const D: usize, S> RowSum<D, &'o mut [f64]> for ScalarSum<S>
where
    S: Fn(usize, usize, f64) -> f64 + Sync,
{
    type Row = f64;

    #[inline(always)]
    fn full_row(&self, i: usize, js: &[u32], ss: &[u8], positions: &[Vector<D>], shifts: &[Vector<D>]) -> f64 {
        scalar_row(i, js, ss, positions, shifts, &self.0)
    }

    #[inline(always)]
    fn half_row(&self) -> f64 {
        0.0
    }

    #[inline(always)]
    fn half_pair(&self, i: usize, j: usize, _d: &Vector<D>, r2: f64, row: &mut f64, out: &mut &'o mut [f64]) {
        *row += (self.0)(i, j, r2);
        out[j] += (self.0)(j, i, r2);
    }

    #[inline(always)]
    fn half_finish(&self, i: usize, row: f64, out: &mut &'o mut [f64]) {
        out[i] += row;
    }
}

/// `out[i] = sum_j s(i, j, r_ij^2) (x_i - x_j)` over the list (the `s` of a half-list pair is
/// applied with opposite signs to both particles). Also writes `virial[i] = sum_j s r^2 / 2`
/// (so that `sum_i virial[i]` is the pair virial `sum_pairs r . F` when `s` is a force
/// scalar). The closure must be symmetric in `i` and `j` for a half list.
pub fn sum_pair_vectors<const D: usize, S>(
    list: &NeighbourList<D>,
    positions: &[Vector<D>],
    scalar: S,
    out: &mut [Vector<D>],
    virial: &mut [f64],
) where
    S: Fn(usize, usize, f64) -> f64 + Sync,
{
    run_rows(list, positions, &VectorSum(scalar), (out, virial));
}

/// `out[i] = sum_j s(i, j, r_ij^2)` over the list: the contribution to `i` from each
/// neighbour `j` (for a half list each pair is evaluated both ways, `s(i, j)` to `i` and
/// `s(j, i)` to `j`). Nothing is added for `i` itself; self terms are the caller's.
pub fn sum_pair_scalars<const D: usize, S>(list: &NeighbourList<D>, positions: &[Vector<D>], scalar: S, out: &mut [f64])
where
    S: Fn(usize, usize, f64) -> f64 + Sync,
{
    run_rows(list, positions, &ScalarSum(scalar), out);
}

/// The smooth-particle density `rho_i = sum_j m_j w(r_ij)`, the self term `m_i w(0)`
/// included, into `out`: the one density summation both SPAM engines use.
pub fn density_sum<const D: usize, K: crate::kernel::WeightFunction>(
    list: &NeighbourList<D>,
    positions: &[Vector<D>],
    masses: &[f64],
    kernel: &K,
    out: &mut Vec<f64>,
) {
    out.resize(positions.len(), 0.0);
    sum_pair_scalars(list, positions, |_, j, r2| masses[j] * kernel.value_r2(r2), out);
    let w0 = kernel.value(0.0);
    for (rho, m) in out.iter_mut().zip(masses) {
        *rho += m * w0;
    }
}

/// Sums a slice in index order: the serial reduction that keeps totals independent of the
/// number of threads.
pub fn ordered_sum(values: &[f64]) -> f64 {
    values.iter().sum()
}
