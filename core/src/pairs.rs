//! Pair loops over a neighbour list: the one place where both engines' hot loops live.
//!
//! An engine supplies only the scalar of a pair (a closure of `i`, `j` and `r^2`); the loop,
//! its order and its parallel split are shared, which is what makes SPAM and MD
//! accumulate their forces in the same order and so lets the Lucy twin agree bit for bit.
//! With a full list every particle's sum is independent, so the loops run in parallel and
//! still give the same bits on any number of threads; with a half list they run in parallel
//! over slabs of cell layers, each slab into its own scratch, and a particle's value is its
//! slabs' scratch values added in slab order, which again no thread count changes.
//!
//! Every pair sum (these and [`crate::pair_terms`]) is one [`RowSum`] run by one driver,
//! [`run_rows`], which owns the full/half skeleton: the parallel split of a full list, the
//! slabs, row order and Newton's-third-law scatter of a half list.
//!
//! A particle's neighbours are summed in [`LANES`] interleaved partial sums, combined in a
//! fixed order at the end: independent chains the processor can overlap and the compiler
//! can put in vector registers, with a summation order that is still fixed.

use crate::neighbour::{ListKind, NeighbourList, split_entry};
use crate::pair_terms::PairSum;
use crate::vector::Vector;
use rayon::prelude::*;
use std::any::Any;
use std::sync::Mutex;

const CHUNK: usize = 256;

/// Scratches of earlier half-list passes, kept for the next: at large N a fresh scratch per
/// slab per pass is a fresh mapping whose pages fault in (a tenth of a step at N = 10^6).
static SCRATCH_POOL: Mutex<Vec<Box<dyn Any + Send>>> = Mutex::new(Vec::new());

/// More scratches than a few passes' worth of slabs are not kept.
const POOL_LIMIT: usize = 256;

/// A zeroed scratch of `len` values, reusing a kept one of the same type when there is one.
fn take_scratch<T: PairSum>(len: usize) -> Vec<T> {
    let kept = SCRATCH_POOL.lock().ok().and_then(|mut pool| {
        let k = pool.iter().position(|b| b.is::<Vec<T>>())?;
        pool.swap_remove(k).downcast::<Vec<T>>().ok()
    });
    let mut scratch = kept.map(|b| *b).unwrap_or_default();
    scratch.clear();
    scratch.resize(len, T::zero());
    scratch
}

/// Keeps a scratch for a later pass.
fn give_back<T: PairSum>(scratch: Vec<T>) {
    if let Ok(mut pool) = SCRATCH_POOL.lock()
        && pool.len() < POOL_LIMIT
    {
        pool.push(Box::new(scratch));
    }
}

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
    /// A half-list slab's own accumulator of `len` zeroed values.
    type Scratch: Send + Sync;
    /// A zeroed scratch.
    fn scratch(len: usize) -> Self::Scratch;
    /// The value in a scratch's `slot`.
    fn read(scratch: &Self::Scratch, slot: usize) -> Self::Value;
    /// `a + b`, as the row sums add.
    fn add(a: Self::Value, b: Self::Value) -> Self::Value;
    /// Hands a scratch back for reuse.
    fn recycle(scratch: Self::Scratch);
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
    type Scratch = Vec<T>;
    fn scratch(len: usize) -> Vec<T> {
        take_scratch(len)
    }
    fn recycle(scratch: Vec<T>) {
        give_back(scratch);
    }
    #[inline(always)]
    fn read(scratch: &Vec<T>, slot: usize) -> T {
        scratch[slot]
    }
    #[inline(always)]
    fn add(mut a: T, b: T) -> T {
        a += b;
        a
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
    type Scratch = (A::Scratch, B::Scratch);
    fn scratch(len: usize) -> Self::Scratch {
        (A::scratch(len), B::scratch(len))
    }
    fn recycle(scratch: Self::Scratch) {
        A::recycle(scratch.0);
        B::recycle(scratch.1);
    }
    #[inline(always)]
    fn read(scratch: &Self::Scratch, slot: usize) -> Self::Value {
        (A::read(&scratch.0, slot), B::read(&scratch.1, slot))
    }
    #[inline(always)]
    fn add(a: Self::Value, b: Self::Value) -> Self::Value {
        (A::add(a.0, b.0), B::add(a.1, b.1))
    }
}

/// One pair sum: what a full-list row computes, and what a half-list pair adds to its row
/// and scatters to its partner. [`run_rows`] supplies the loops.
pub(crate) trait RowSum<const D: usize, O: Outputs>: Sync {
    /// A half-list row's running sum for its own particle.
    type Row;

    /// Particle `i`'s whole sum over its full-list entries `es` (neighbours and image shifts,
    /// [`split_entry`]).
    fn full_row(&self, i: usize, es: &[u32], positions: &[Vector<D>], shifts: &[Vector<D>]) -> O::Value;

    /// An empty half-list row.
    fn half_row(&self) -> Self::Row;

    /// The half-list pair `(i, j)`, `d = x_i - x_j` with its shift, `r2 = |d|^2`: adds the
    /// contribution to `i` into `row` and scatters the one to `j` into slot `slot_j` of the
    /// slab's scratch.
    #[allow(clippy::too_many_arguments)]
    fn half_pair(
        &self,
        i: usize,
        j: usize,
        slot_j: usize,
        d: &Vector<D>,
        r2: f64,
        row: &mut Self::Row,
        out: &mut O::Scratch,
    );

    /// Adds a finished half-list row into particle `i`'s slot of the slab's scratch.
    fn half_finish(&self, slot_i: usize, row: Self::Row, out: &mut O::Scratch);

    /// Row `i`'s half-list pairs (entries `es`), in entry order: each pair's
    /// [`half_pair`](Self::half_pair) into `row` and the scratch slot `slot(j)`. A sum may
    /// override it to prepare several pairs at once, calling `half_pair`'s arithmetic in
    /// the same order.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn half_pairs(
        &self,
        i: usize,
        es: &[u32],
        positions: &[Vector<D>],
        shifts: &[Vector<D>],
        slot: impl Fn(usize) -> usize,
        row: &mut Self::Row,
        out: &mut O::Scratch,
    ) {
        let xi = positions[i];
        for &e in es {
            let (j, s) = split_entry::<D>(e);
            let d = (xi - positions[j]) + shifts[s];
            let r2 = d.norm_squared();
            self.half_pair(i, j, slot(j), &d, r2, row, out);
        }
    }
}

/// The one full/half pair-loop driver. A full list: each particle's row on its own, in
/// parallel over a fixed split of particles (never dependent on the number of threads). A
/// half list: the slabs in parallel, each running its rows in cell order into its own zeroed
/// scratch, every pair evaluated once and scattered; then each particle's value is the sum
/// of its slot in the slab before (when that slab reaches its layer), its own slab and the
/// slab after, in that order. The slabs depend only on the cell grid, so neither step
/// depends on the number of threads.
#[inline(always)]
pub(crate) fn run_rows<const D: usize, O: Outputs, R: RowSum<D, O>>(
    list: &NeighbourList<D>,
    positions: &[Vector<D>],
    sum: &R,
    out: O,
) {
    let shifts = list.shift_table();
    match list.kind() {
        ListKind::Full => {
            out.pieces(CHUNK).enumerate().for_each(|(chunk, mut piece)| {
                let first = chunk * CHUNK;
                for k in 0..piece.count() {
                    let i = first + k;
                    piece.set(k, sum.full_row(i, list.entries(i), positions, shifts));
                }
            });
        }
        ListKind::Half => {
            let split = list.half_split();
            // rank.len() = the list's particles <= u32::MAX (checked at build).
            let n = split.rank.len() as u32;
            let scratches: Vec<O::Scratch> = split
                .slabs
                .par_iter()
                .map(|slab| {
                    let mut scratch = O::scratch(slab.len as usize);
                    for k in slab.start..slab.end {
                        let i = split.order[k as usize] as usize;
                        let mut row = sum.half_row();
                        let slot = |j: usize| slab.slot(split.rank[j], n);
                        sum.half_pairs(i, list.entries(i), positions, shifts, slot, &mut row, &mut scratch);
                        sum.half_finish(slab.slot(k, n), row, &mut scratch);
                    }
                    scratch
                })
                .collect();
            out.pieces(CHUNK).enumerate().for_each(|(chunk, mut piece)| {
                let first = chunk * CHUNK;
                for k in 0..piece.count() {
                    let r = split.rank[first + k];
                    let s = split.slab[first + k] as usize;
                    let slab = &split.slabs[s];
                    let mut value = O::read(&scratches[s], slab.slot(r, n));
                    if r < slab.first_end && slab.has_prev {
                        let p = split.prev(s);
                        value = O::add(O::read(&scratches[p], split.slabs[p].slot(r, n)), value);
                    }
                    if r >= slab.last_start && slab.has_next {
                        let q = split.next(s);
                        value = O::add(value, O::read(&scratches[q], split.slabs[q].slot(r, n)));
                    }
                    piece.set(k, value);
                }
            });
            scratches.into_iter().for_each(O::recycle);
        }
    }
}

#[inline(always)]
fn combine(lanes: &[f64; LANES]) -> f64 {
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3])
}

/// Entries per block of the row loops: two of [`LANES`], so that a machine with 8-wide
/// vector units (AVX-512) can compute a whole block's displacements, square roots and kernels
/// at once. Entry `k` of a block still goes into lane `k % LANES`, first the block's first
/// half then its second, which is the order the row's entries come in: the sums are the
/// same bits as with blocks of [`LANES`].
const BLOCK: usize = 2 * LANES;

/// Displacements `x_i - x_j + shift` of `W` entries, structure-of-arrays across the
/// entries, one operation at a time (so the compiler can put them in vector registers: one
/// vsqrtpd for a block), and their squared lengths.
#[inline(always)]
fn lane_block<const D: usize, const W: usize>(
    xi: &Vector<D>,
    eb: &[u32; W],
    positions: &[Vector<D>],
    shifts: &[Vector<D>],
) -> ([[f64; W]; D], [f64; W]) {
    let mut d = [[0.0f64; W]; D];
    for l in 0..W {
        let (j, s) = split_entry::<D>(eb[l]);
        let (xj, shift) = (positions[j], shifts[s]);
        for a in 0..D {
            d[a][l] = (xi[a] - xj[a]) + shift[a];
        }
    }
    let mut r2 = [0.0f64; W];
    for a in 0..D {
        for l in 0..W {
            r2[l] += d[a][l] * d[a][l];
        }
    }
    (d, r2)
}

/// A row split into blocks of `BLOCK`, at most one block of [`LANES`] after them, and a
/// tail of fewer than [`LANES`] entries.
struct RowParts<'a> {
    blocks: &'a [[u32; BLOCK]],
    quad: Option<&'a [u32; LANES]>,
    tail: &'a [u32],
}

#[inline(always)]
fn row_parts(es: &[u32]) -> RowParts<'_> {
    let (blocks, mut tail) = es.as_chunks::<BLOCK>();
    let mut quad = None;
    if let Some((q, t)) = tail.split_first_chunk::<LANES>() {
        (quad, tail) = (Some(q), t);
    }
    RowParts { blocks, quad, tail }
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

/// `sum_j s(i, j, r^2) (x_i - x_j)` and, when `VIRIAL`, `sum_j s r^2` (else 0) over one row
/// of a list.
#[inline(always)]
fn vector_row<const D: usize, const VIRIAL: bool, S>(
    i: usize,
    es: &[u32],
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
    let parts = row_parts(es);
    for eb in parts.blocks {
        let (d, r2) = lane_block(&xi, eb, positions, shifts);
        let mut f = [0.0f64; BLOCK];
        for l in 0..BLOCK {
            f[l] = scalar(i, split_entry::<D>(eb[l]).0, r2[l]);
        }
        for half in [0, LANES] {
            for a in 0..D {
                for l in 0..LANES {
                    acc[a][l] += f[half + l] * d[a][half + l];
                }
            }
            if VIRIAL {
                for l in 0..LANES {
                    vir[l] += f[half + l] * r2[half + l];
                }
            }
        }
    }
    if let Some(eb) = parts.quad {
        let (d, r2) = lane_block(&xi, eb, positions, shifts);
        let mut f = [0.0f64; LANES];
        for l in 0..LANES {
            f[l] = scalar(i, split_entry::<D>(eb[l]).0, r2[l]);
        }
        for a in 0..D {
            for l in 0..LANES {
                acc[a][l] += f[l] * d[a][l];
            }
        }
        if VIRIAL {
            for l in 0..LANES {
                vir[l] += f[l] * r2[l];
            }
        }
    }
    for (l, &e) in parts.tail.iter().enumerate() {
        let (j, s) = split_entry::<D>(e);
        let (d, r2) = single(&xi, &positions[j], &shifts[s]);
        let f = scalar(i, j, r2);
        for a in 0..D {
            acc[a][l] += f * d[a];
        }
        if VIRIAL {
            vir[l] += f * r2;
        }
    }
    (Vector::<D>::from_fn(|a, _| combine(&acc[a])), combine(&vir))
}

/// `sum_j s(i, j, r^2)` over one row of a list.
#[inline(always)]
fn scalar_row<const D: usize, S>(i: usize, es: &[u32], positions: &[Vector<D>], shifts: &[Vector<D>], scalar: &S) -> f64
where
    S: Fn(usize, usize, f64) -> f64,
{
    let xi = positions[i];
    let mut acc = [0.0f64; LANES];
    let parts = row_parts(es);
    for eb in parts.blocks {
        let (_, r2) = lane_block(&xi, eb, positions, shifts);
        let mut f = [0.0f64; BLOCK];
        for l in 0..BLOCK {
            f[l] = scalar(i, split_entry::<D>(eb[l]).0, r2[l]);
        }
        for half in [0, LANES] {
            for l in 0..LANES {
                acc[l] += f[half + l];
            }
        }
    }
    if let Some(eb) = parts.quad {
        let (_, r2) = lane_block(&xi, eb, positions, shifts);
        for l in 0..LANES {
            acc[l] += scalar(i, split_entry::<D>(eb[l]).0, r2[l]);
        }
    }
    for (l, &e) in parts.tail.iter().enumerate() {
        let (j, s) = split_entry::<D>(e);
        let (_, r2) = single(&xi, &positions[j], &shifts[s]);
        acc[l] += scalar(i, j, r2);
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
    fn full_row(&self, i: usize, es: &[u32], positions: &[Vector<D>], shifts: &[Vector<D>]) -> (Vector<D>, f64) {
        let (acc, vir) = vector_row::<D, true, S>(i, es, positions, shifts, &self.0);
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
        slot_j: usize,
        d: &Vector<D>,
        r2: f64,
        row: &mut Self::Row,
        out: &mut (Vec<Vector<D>>, Vec<f64>),
    ) {
        let f = (self.0)(i, j, r2);
        row.0 += d * f;
        out.0[slot_j] -= d * f;
        row.1 += f * r2;
        out.1[slot_j] += 0.5 * f * r2;
    }

    #[inline(always)]
    fn half_finish(&self, slot_i: usize, row: Self::Row, out: &mut (Vec<Vector<D>>, Vec<f64>)) {
        out.0[slot_i] += row.0;
        out.1[slot_i] += 0.5 * row.1;
    }
}

/// [`sum_pair_forces`] as a [`RowSum`]: [`VectorSum`] without the virial, so a step pays
/// for no more than its forces.
struct ForceSum<S>(S);

impl<const D: usize, S> RowSum<D, &mut [Vector<D>]> for ForceSum<S>
where
    S: Fn(usize, usize, f64) -> f64 + Sync,
{
    type Row = Vector<D>;

    #[inline(always)]
    fn full_row(&self, i: usize, es: &[u32], positions: &[Vector<D>], shifts: &[Vector<D>]) -> Vector<D> {
        vector_row::<D, false, S>(i, es, positions, shifts, &self.0).0
    }

    #[inline(always)]
    fn half_row(&self) -> Vector<D> {
        Vector::<D>::zeros()
    }

    #[inline(always)]
    fn half_pair(
        &self,
        i: usize,
        j: usize,
        slot_j: usize,
        d: &Vector<D>,
        r2: f64,
        row: &mut Vector<D>,
        out: &mut Vec<Vector<D>>,
    ) {
        let f = (self.0)(i, j, r2);
        *row += d * f;
        out[slot_j] -= d * f;
    }

    #[inline(always)]
    fn half_finish(&self, slot_i: usize, row: Vector<D>, out: &mut Vec<Vector<D>>) {
        out[slot_i] += row;
    }
}

/// [`sum_pair_scalars`] as a [`RowSum`].
struct ScalarSum<S>(S);

impl<const D: usize, S> RowSum<D, &mut [f64]> for ScalarSum<S>
where
    S: Fn(usize, usize, f64) -> f64 + Sync,
{
    type Row = f64;

    #[inline(always)]
    fn full_row(&self, i: usize, es: &[u32], positions: &[Vector<D>], shifts: &[Vector<D>]) -> f64 {
        scalar_row(i, es, positions, shifts, &self.0)
    }

    #[inline(always)]
    fn half_row(&self) -> f64 {
        0.0
    }

    #[inline(always)]
    fn half_pair(&self, i: usize, j: usize, slot_j: usize, _d: &Vector<D>, r2: f64, row: &mut f64, out: &mut Vec<f64>) {
        *row += (self.0)(i, j, r2);
        out[slot_j] += (self.0)(j, i, r2);
    }

    #[inline(always)]
    fn half_finish(&self, slot_i: usize, row: f64, out: &mut Vec<f64>) {
        out[slot_i] += row;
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

/// `out[i] = sum_j s(i, j, r_ij^2) (x_i - x_j)` over the list: the forces of
/// [`sum_pair_vectors`], the same bits, without its virial (a step needs only the forces; the
/// virial is an observable, [`pair_virial`] at the samples). `s` must be symmetric for a half
/// list.
pub fn sum_pair_forces<const D: usize, S>(
    list: &NeighbourList<D>,
    positions: &[Vector<D>],
    scalar: S,
    out: &mut [Vector<D>],
) where
    S: Fn(usize, usize, f64) -> f64 + Sync,
{
    run_rows(list, positions, &ForceSum(scalar), out);
}

/// `virial[i] = sum_j s(i, j, r_ij^2) r_ij^2 / 2`: the per-particle virial of
/// [`sum_pair_vectors`], the same bits (halving is exact, so halving each term or the sum
/// rounds alike, and the lanes are the same), in a pass of its own. `s` must be symmetric for
/// a half list.
pub fn pair_virial<const D: usize, S>(list: &NeighbourList<D>, positions: &[Vector<D>], scalar: S, virial: &mut [f64])
where
    S: Fn(usize, usize, f64) -> f64 + Sync,
{
    sum_pair_scalars(list, positions, |i, j, r2| 0.5 * (scalar(i, j, r2) * r2), virial);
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
    out.par_chunks_mut(crate::ELEMENT_PIECE).zip(masses.par_chunks(crate::ELEMENT_PIECE)).for_each(|(rho, m)| {
        for (rho, m) in rho.iter_mut().zip(m) {
            *rho += m * w0;
        }
    });
}

/// `a_i = F_i / m_i` in place, in parallel pieces (element-wise: the same bits on any number
/// of threads).
pub fn divide_by_masses<const D: usize>(forces: &mut [Vector<D>], masses: &[f64]) {
    forces.par_chunks_mut(crate::ELEMENT_PIECE).zip(masses.par_chunks(crate::ELEMENT_PIECE)).for_each(|(f, m)| {
        for (f, m) in f.iter_mut().zip(m) {
            *f /= *m;
        }
    });
}

/// Sums a slice in index order: the serial reduction that keeps totals independent of the
/// number of threads.
pub fn ordered_sum(values: &[f64]) -> f64 {
    values.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Boundary, SimulationBox};
    use crate::rng::Rng;

    /// The documented order, written plainly: entry `k` of a row goes into lane `k % LANES`,
    /// the lanes combined as `(l0 + l1) + (l2 + l3)`.
    fn reference_row<const D: usize>(
        list: &NeighbourList<D>,
        positions: &[Vector<D>],
        i: usize,
        s: &impl Fn(usize, usize, f64) -> f64,
    ) -> (Vector<D>, f64, f64) {
        let mut acc = [[0.0f64; LANES]; D];
        let mut vir = [0.0f64; LANES];
        let mut sca = [0.0f64; LANES];
        for (k, (j, shift)) in list.neighbours_of(i).enumerate() {
            let l = k % LANES;
            let mut d = [0.0f64; D];
            let mut r2 = 0.0;
            for a in 0..D {
                d[a] = (positions[i][a] - positions[j][a]) + shift[a];
            }
            for a in 0..D {
                r2 += d[a] * d[a];
            }
            let f = s(i, j, r2);
            for a in 0..D {
                acc[a][l] += f * d[a];
            }
            vir[l] += f * r2;
            sca[l] += f;
        }
        (Vector::<D>::from_fn(|a, _| combine(&acc[a])), 0.5 * combine(&vir), combine(&sca))
    }

    /// Rows of every length (so every split into blocks of 8, a block of 4 and a tail) in
    /// 2D and 3D, periodic and open boxes: the blocked loops give exactly the reference's bits.
    fn blocked_rows_match_the_reference<const D: usize>(boundary: Boundary, seed: u64) -> crate::Result<()> {
        let mut rng = Rng::new(seed);
        let side = 9.0;
        let bx = SimulationBox::<D>::new(Vector::<D>::zeros(), Vector::<D>::repeat(side), [boundary; D])?;
        let n = if D == 2 { 400 } else { 900 };
        let positions: Vec<Vector<D>> = (0..n).map(|_| Vector::<D>::from_fn(|_, _| side * rng.uniform())).collect();
        let masses: Vec<f64> = (0..n).map(|_| 0.5 + rng.uniform()).collect();
        let mut list = NeighbourList::<D>::new(2.0, 0.25, ListKind::Full, None)?;
        list.build(&positions, &bx)?;
        let lengths: std::collections::BTreeSet<usize> = (0..n).map(|i| list.entries(i).len()).collect();
        assert!((0..2 * BLOCK).all(|len| lengths.iter().any(|&l| l % (2 * BLOCK) == len)), "{lengths:?}");
        // Asymmetric and with a square root, like the engines' scalars.
        let s = |i: usize, j: usize, r2: f64| masses[j] * (4.0 - r2).max(0.0) * r2.sqrt() + 1e-3 * masses[i];
        let mut forces = vec![Vector::<D>::zeros(); n];
        let mut virial = vec![0.0; n];
        let mut scalars = vec![0.0; n];
        sum_pair_vectors(&list, &positions, s, &mut forces, &mut virial);
        sum_pair_scalars(&list, &positions, s, &mut scalars);
        for i in 0..n {
            let (f, v, c) = reference_row(&list, &positions, i, &s);
            let bits = |x: &Vector<D>| x.iter().map(|c| c.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&forces[i]), bits(&f), "force of {i}");
            assert_eq!(virial[i].to_bits(), v.to_bits(), "virial of {i}");
            assert_eq!(scalars[i].to_bits(), c.to_bits(), "scalar of {i}");
        }
        Ok(())
    }

    /// A half list over many slabs (2D and 3D, periodic and open): the same sums as a full
    /// list to rounding, and the same bits on 1, 2 and 3 threads.
    fn half_slabs_match_the_full_list_on_any_threads<const D: usize>(
        boundary: Boundary,
        seed: u64,
    ) -> crate::Result<()> {
        let mut rng = Rng::new(seed);
        let side = if D == 2 { 40.0 } else { 16.0 };
        let bx = SimulationBox::<D>::new(Vector::<D>::zeros(), Vector::<D>::repeat(side), [boundary; D])?;
        let n = if D == 2 { 1600 } else { 4096 };
        let positions: Vec<Vector<D>> = (0..n).map(|_| Vector::<D>::from_fn(|_, _| side * rng.uniform())).collect();
        let masses: Vec<f64> = (0..n).map(|_| 0.5 + rng.uniform()).collect();
        let mut full = NeighbourList::<D>::new(1.8, 0.2, ListKind::Full, None)?;
        let mut half = NeighbourList::<D>::new(1.8, 0.2, ListKind::Half, None)?;
        full.build(&positions, &bx)?;
        half.build(&positions, &bx)?;
        assert!(half.half_split().slabs.len() >= 3, "{} slabs", half.half_split().slabs.len());
        assert_eq!(2 * half.len(), full.len());
        // Symmetric, with a square root, like a force scalar; the density's `m_j w`.
        let force = |i: usize, j: usize, r2: f64| (masses[i] * masses[j]) * (4.0 - r2).max(0.0) * r2.sqrt();
        let weight = |_: usize, j: usize, r2: f64| masses[j] * (4.0 - r2).max(0.0);
        let run = |list: &NeighbourList<D>, threads: usize| -> crate::Result<_> {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| crate::CoreError::invalid("threads", e.to_string()))?;
            Ok(pool.install(|| {
                let mut forces = vec![Vector::<D>::zeros(); n];
                let mut virial = vec![0.0; n];
                let mut density = vec![0.0; n];
                sum_pair_vectors(list, &positions, force, &mut forces, &mut virial);
                sum_pair_scalars(list, &positions, weight, &mut density);
                (forces, virial, density)
            }))
        };
        let (ff, fv, fd) = run(&full, 1)?;
        let one = run(&half, 1)?;
        for i in 0..n {
            assert!((one.0[i] - ff[i]).norm() <= 1e-12 * (1.0 + ff[i].norm()), "force of {i}");
            assert!((one.1[i] - fv[i]).abs() <= 1e-12 * (1.0 + fv[i].abs()), "virial of {i}");
            assert!((one.2[i] - fd[i]).abs() <= 1e-12 * (1.0 + fd[i].abs()), "density of {i}");
        }
        for threads in [2, 3] {
            assert!(run(&half, threads)? == one, "{threads} threads");
        }
        Ok(())
    }

    /// The forces without the virial, and the virial in its own pass, are the bits of the
    /// pass that computes both, on full and half lists.
    fn split_passes_keep_the_bits<const D: usize>(boundary: Boundary, seed: u64) -> crate::Result<()> {
        let mut rng = Rng::new(seed);
        let side = if D == 2 { 24.0 } else { 12.0 };
        let bx = SimulationBox::<D>::new(Vector::<D>::zeros(), Vector::<D>::repeat(side), [boundary; D])?;
        let n = if D == 2 { 900 } else { 1500 };
        let positions: Vec<Vector<D>> = (0..n).map(|_| Vector::<D>::from_fn(|_, _| side * rng.uniform())).collect();
        let masses: Vec<f64> = (0..n).map(|_| 0.5 + rng.uniform()).collect();
        // Symmetric (a half list needs it), with a square root, and spanning many binades.
        let force =
            |i: usize, j: usize, r2: f64| (masses[i] * masses[j]) * (4.0 - r2).max(0.0).powi(3) / (0.1 + r2.sqrt());
        for kind in [ListKind::Full, ListKind::Half] {
            let mut list = NeighbourList::<D>::new(2.0, 0.2, kind, None)?;
            list.build(&positions, &bx)?;
            let mut both = vec![Vector::<D>::zeros(); n];
            let mut both_virial = vec![0.0; n];
            sum_pair_vectors(&list, &positions, force, &mut both, &mut both_virial);
            let mut forces = vec![Vector::<D>::zeros(); n];
            let mut virial = vec![1.0; n];
            sum_pair_forces(&list, &positions, force, &mut forces);
            pair_virial(&list, &positions, force, &mut virial);
            let bits = |v: &[Vector<D>]| {
                v.iter().flat_map(|x| x.iter().map(|c| c.to_bits()).collect::<Vec<_>>()).collect::<Vec<_>>()
            };
            assert_eq!(bits(&forces), bits(&both), "{kind:?} forces");
            let vbits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(vbits(&virial), vbits(&both_virial), "{kind:?} virial");
            assert!(virial.iter().any(|&v| v != 0.0), "a virial to compare");
        }
        Ok(())
    }

    #[test]
    fn forces_and_virial_in_separate_passes_are_the_same_bits() -> crate::Result<()> {
        split_passes_keep_the_bits::<2>(Boundary::Periodic, 21)?;
        split_passes_keep_the_bits::<2>(Boundary::Open, 22)?;
        split_passes_keep_the_bits::<3>(Boundary::Periodic, 23)?;
        split_passes_keep_the_bits::<3>(Boundary::Open, 24)
    }

    #[test]
    fn half_lists_are_the_full_sums_in_bits_no_thread_count_changes() -> crate::Result<()> {
        half_slabs_match_the_full_list_on_any_threads::<2>(Boundary::Periodic, 11)?;
        half_slabs_match_the_full_list_on_any_threads::<2>(Boundary::Open, 12)?;
        half_slabs_match_the_full_list_on_any_threads::<3>(Boundary::Periodic, 13)?;
        half_slabs_match_the_full_list_on_any_threads::<3>(Boundary::Open, 14)
    }

    #[test]
    fn blocked_rows_are_the_bits_of_the_documented_order() -> crate::Result<()> {
        blocked_rows_match_the_reference::<2>(Boundary::Periodic, 3)?;
        blocked_rows_match_the_reference::<2>(Boundary::Open, 4)?;
        blocked_rows_match_the_reference::<3>(Boundary::Periodic, 5)?;
        blocked_rows_match_the_reference::<3>(Boundary::Open, 6)
    }
}
