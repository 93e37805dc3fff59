//! Neighbour search: a cell list feeding a Verlet list with a skin.
//!
//! The list holds every pair closer than `cutoff + skin` when it was built, and stays valid
//! until some particle has moved more than half the skin; [`NeighbourList::ensure`] checks
//! that and rebuilds. Each entry stores the periodic image shift fixed at build time, so the
//! pair loops add a shift instead of doing a minimum-image step per pair; this stays right
//! as long as positions are not wrapped between builds, which is why wrapping happens only
//! in [`NeighbourList::maintain`], right before a rebuild.
//!
//! Order is deterministic: each particle's neighbours come in a fixed scan order (cells of
//! the stencil in turn, each cell's particles by index), the same whatever the number of
//! threads that built the list.

use crate::error::{CoreError, Result};
use crate::geometry::SimulationBox;
use crate::vector::Vector;
use rayon::prelude::*;

/// Which pairs a list stores.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ListKind {
    /// Each pair once: under the particle in the lower cell of the grid's linear order, or
    /// the lower index within a cell (so a build scans half the stencil): half the pair work. The
    /// Newton's-third-law scatter to `j` runs in parallel over slabs of cell layers, each
    /// into its own scratch, added in a fixed order: the same bits on any number of threads.
    Half,
    /// Each pair under both particles: twice the pair work, no write conflicts, so the
    /// pair loops run in parallel and give the same bits on any number of threads.
    Full,
}

/// Particles per parallel work unit; fixed, so the work split never depends on threads.
const CHUNK: usize = 512;

/// Cells per parallel work unit of a build.
const CELL_CHUNK: usize = 16;

/// The largest dimension whose `3^D` image-shift codes leave an entry room for a useful
/// index (8 bits of codes in 5D, 2^24 particles).
const MAX_DIMENSION: usize = 5;

/// Particle indices and row offsets are stored as `u32`.
const MAX_INDEX: usize = u32::MAX as usize;

/// Bits of an entry that hold its image-shift code (one of `3^D`): 2 in 1D, 4 in 2D, 5 in
/// 3D. The neighbour's index takes the bits above them, so the list has one `u32` per entry
/// (a byte less than an index and a separate shift byte, and one stream to read, not two).
pub const fn shift_bits(dimension: usize) -> u32 {
    let mut codes = 1u32;
    let mut a = 0;
    while a < dimension {
        codes *= 3;
        a += 1;
    }
    u32::BITS - (codes - 1).leading_zeros()
}

/// The most particles a `D`-dimensional list can index next to its shift codes: 2^28 - 1
/// in 2D, 2^27 - 1 in 3D.
pub const fn max_particles(dimension: usize) -> usize {
    (u32::MAX >> shift_bits(dimension)) as usize
}

/// An entry's neighbour index and image-shift index (into [`NeighbourList::shift_table`]).
#[inline(always)]
pub fn split_entry<const D: usize>(entry: u32) -> (usize, usize) {
    ((entry >> shift_bits(D)) as usize, (entry & ((1 << shift_bits(D)) - 1)) as usize)
}

/// Where one particle's row lives: its block and its place in the block.
#[derive(Clone, Copy, Debug, Default)]
struct RowRef {
    block: u32,
    offset: u32,
    len: u32,
}

/// The rows of one work unit of cells, in cell order, as the build wrote them. The blocks
/// are the list's storage: a build fills them in place (each keeps its capacity from the
/// last build), so the list is never held twice, as it was when rows were copied out into
/// particle order.
#[derive(Clone, Debug, Default)]
struct Block {
    /// (particle, entries) of each row, in the order they were written.
    rows: Vec<(u32, u32)>,
    /// The rows' entries, each a neighbour index and its shift code ([`split_entry`]).
    entries: Vec<u32>,
}

/// A Verlet neighbour list: each particle's row of neighbour indices and image shifts.
#[derive(Clone, Debug)]
pub struct NeighbourList<const D: usize> {
    cutoff: f64,
    skin: f64,
    kind: ListKind,
    capacity: Option<usize>,
    rows: Vec<RowRef>,
    blocks: Vec<Block>,
    entries: usize,
    shift_table: Vec<Vector<D>>,
    reference: Vec<Vector<D>>,
    builds: u64,
    built: bool,
    /// Built by `ensure` from positions that `maintain` had not wrapped.
    built_unwrapped: bool,
    /// Largest displacement since the build, at the last `maintain`.
    last_displacement: f64,
    half_split: HalfSplit,
}

/// Most slabs a half list's rows are split into: enough to share among threads, few enough
/// that the slabs' scratch (each slab's own layers and one layer more) stays small.
const MAX_SLABS: usize = 32;
const _: () = assert!(MAX_SLABS <= 256, "a particle's slab is stored in a byte");

/// A run of whole cell layers (along the last axis) of a half list: its rows are summed
/// serially into a scratch that covers its own layers and the layer after them (the first
/// slab's also the last layer, when the last axis is periodic), which is all a row of the
/// half stencil can scatter into.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Slab {
    /// Ranks (places in cell order) of the slab's own particles: `start..end`.
    pub(crate) start: u32,
    pub(crate) end: u32,
    /// End of the ranks of the slab's first layer; start of those of its last.
    pub(crate) first_end: u32,
    pub(crate) last_start: u32,
    /// The rank of the scratch's first slot (cyclically: a periodic last axis wraps) and its
    /// length.
    pub(crate) base: u32,
    pub(crate) len: u32,
    /// Whether the slab before (after) it scatters into its first (last) layer: the slab
    /// before does for every slab but the first; the first slab into the last slab's last
    /// layer across a periodic last axis.
    pub(crate) has_prev: bool,
    pub(crate) has_next: bool,
}

impl Slab {
    /// The scratch slot of the particle at `rank` (which lies in the layers the scratch
    /// covers), of `n` ranks in all.
    #[inline(always)]
    pub(crate) fn slot(&self, rank: u32, n: u32) -> usize {
        // Branch-free: below `base` only where the scratch wraps past the last rank.
        let t = rank.wrapping_sub(self.base);
        t.wrapping_add(n * u32::from(rank < self.base)) as usize
    }
}

/// How a half list's rows are shared out so that the sums are the same bits on any number
/// of threads: the particles in cell order (`rank`, `order`), cut into slabs of whole cell
/// layers whose number depends only on the grid. Each slab sums its rows in cell order into
/// its own scratch; a particle's value is then its slabs' scratch values added in slab order.
#[derive(Clone, Debug, Default)]
pub(crate) struct HalfSplit {
    /// `rank[i]`: particle `i`'s place in cell order.
    pub(crate) rank: Vec<u32>,
    /// `order[k]`: the particle at place `k`.
    pub(crate) order: Vec<u32>,
    /// `slab[i]`: the slab of particle `i`.
    pub(crate) slab: Vec<u8>,
    pub(crate) slabs: Vec<Slab>,
}

impl HalfSplit {
    /// The slab before / after slab `s` (cyclically).
    #[inline(always)]
    pub(crate) fn prev(&self, s: usize) -> usize {
        if s == 0 { self.slabs.len() - 1 } else { s - 1 }
    }

    #[inline(always)]
    pub(crate) fn next(&self, s: usize) -> usize {
        if s + 1 == self.slabs.len() { 0 } else { s + 1 }
    }

    fn heap_bytes(&self) -> usize {
        (self.rank.capacity() + self.order.capacity()) * size_of::<u32>()
            + self.slab.capacity()
            + self.slabs.capacity() * size_of::<Slab>()
    }

    /// The split of `n` particles binned on a grid of `layers` layers along the last axis
    /// (`layer_start[l]`: the first rank of layer `l`, `layer_start[layers] = n`).
    /// The binning's `members` (particles in cell order) become the split's `order`.
    fn build(&mut self, members: Vec<u32>, layer_start: &[usize], periodic_last: bool) {
        let n = members.len();
        let layers = layer_start.len() - 1;
        self.order = members;
        let members = &self.order;
        self.rank.clear();
        self.rank.resize(n, 0);
        for (k, &i) in members.iter().enumerate() {
            // k < n <= max_particles(D) (checked by the caller).
            self.rank[i as usize] = k as u32;
        }
        self.slabs.clear();
        self.slab.clear();
        self.slab.resize(n, 0);
        let count = |l: usize| layer_start[l + 1] - layer_start[l];
        // Two layers at least per slab, so a particle is scattered into by at most the slabs
        // either side of its own, and never twice by one.
        let nslabs = if layers >= 4 { (layers / 2).min(MAX_SLABS) } else { 1 };
        if nslabs == 1 {
            self.slabs.push(Slab {
                start: 0,
                end: n as u32,
                first_end: n as u32,
                last_start: 0,
                base: 0,
                len: n as u32,
                has_prev: false,
                has_next: false,
            });
            return;
        }
        let width = layers / nslabs;
        for s in 0..nslabs {
            let a = s * width;
            let b = if s + 1 == nslabs { layers } else { a + width };
            // A half list's rows (the half stencil) reach the layer after theirs, and the
            // first layer's rows also the last layer, across a periodic last axis: that is
            // all the scratch needs beyond the slab's own layers.
            let lower = (s == 0 && periodic_last).then_some(layers - 1);
            let upper = (s + 1 < nslabs).then_some(b);
            let own = layer_start[b] - layer_start[a];
            let len = own + lower.map_or(0, count) + upper.map_or(0, count);
            let base = lower.map_or(layer_start[a], |l| layer_start[l]);
            self.slabs.push(Slab {
                start: layer_start[a] as u32,
                end: layer_start[b] as u32,
                first_end: layer_start[a + 1] as u32,
                last_start: layer_start[b - 1] as u32,
                base: base as u32,
                len: len as u32,
                has_prev: s > 0,
                has_next: s + 1 == nslabs && periodic_last,
            });
            for &i in &self.order[layer_start[a]..layer_start[b]] {
                // s < MAX_SLABS <= 256.
                self.slab[i as usize] = s as u8;
            }
        }
    }
}

/// What decides a list's next rebuild, and with it the order of every pair sum until then:
/// the positions it was built from and its upkeep flags (for a checkpoint).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ListUpkeep<const D: usize> {
    /// Whether the list has been built.
    pub built: bool,
    /// The positions of the last build.
    pub reference: Vec<Vector<D>>,
    /// Built by `ensure` from positions `maintain` had not wrapped.
    pub built_unwrapped: bool,
    /// Largest displacement since the build, at the last `maintain`.
    pub last_displacement: f64,
}

impl<const D: usize> NeighbourList<D> {
    /// A list for interactions of range `cutoff`, kept with `skin`. `capacity`, when set,
    /// bounds the neighbours per particle: exceeding it is an error, never a silent growth.
    pub fn new(cutoff: f64, skin: f64, kind: ListKind, capacity: Option<usize>) -> Result<Self> {
        if !(cutoff.is_finite() && cutoff > 0.0) {
            return Err(CoreError::invalid("cutoff", format!("a finite range > 0, got {cutoff}")));
        }
        if !(skin.is_finite() && skin >= 0.0) {
            return Err(CoreError::invalid("skin", format!("a finite distance >= 0, got {skin}")));
        }
        if D > MAX_DIMENSION {
            return Err(CoreError::invalid(
                "dimension",
                format!(
                    "at most {MAX_DIMENSION} for a neighbour list (its 3^D image-shift codes share a u32 with each neighbour index), got {D}"
                ),
            ));
        }
        Ok(Self {
            cutoff,
            skin,
            kind,
            capacity,
            rows: Vec::new(),
            blocks: Vec::new(),
            entries: 0,
            shift_table: Vec::new(),
            reference: Vec::new(),
            builds: 0,
            built: false,
            built_unwrapped: false,
            last_displacement: 0.0,
            half_split: HalfSplit::default(),
        })
    }

    /// What decides the next rebuild (for a checkpoint).
    pub fn upkeep(&self) -> ListUpkeep<D> {
        ListUpkeep {
            built: self.built,
            reference: self.reference.clone(),
            built_unwrapped: self.built_unwrapped,
            last_displacement: self.last_displacement,
        }
    }

    /// Rebuilds the list from `upkeep`'s reference positions (a build is a function of the
    /// positions and the box, so this is the list the checkpointed run held) and takes up
    /// its flags.
    pub fn restore_upkeep(&mut self, upkeep: &ListUpkeep<D>, bx: &SimulationBox<D>) -> Result<()> {
        if upkeep.built {
            self.build(&upkeep.reference, bx)?;
        } else {
            self.invalidate();
        }
        self.built_unwrapped = upkeep.built_unwrapped;
        self.last_displacement = upkeep.last_displacement;
        Ok(())
    }

    /// The interaction range.
    pub fn cutoff(&self) -> f64 {
        self.cutoff
    }

    /// The skin.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// The parallel split of a half list's rows (empty for a full list).
    #[inline(always)]
    pub(crate) fn half_split(&self) -> &HalfSplit {
        &self.half_split
    }

    /// Half or full.
    pub fn kind(&self) -> ListKind {
        self.kind
    }

    /// How many times the list has been built.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Number of stored entries (pairs for a half list, twice that for a full list).
    pub fn len(&self) -> usize {
        self.entries
    }

    /// Whether the list has no entries.
    pub fn is_empty(&self) -> bool {
        self.entries == 0
    }

    /// Heap bytes the list holds (capacities, not lengths): its rows, their index, the
    /// reference positions and the shift table.
    pub fn heap_bytes(&self) -> usize {
        let blocks: usize = self
            .blocks
            .iter()
            .map(|b| b.rows.capacity() * size_of::<(u32, u32)>() + b.entries.capacity() * size_of::<u32>())
            .sum();
        blocks
            + self.blocks.capacity() * size_of::<Block>()
            + self.rows.capacity() * size_of::<RowRef>()
            + self.reference.capacity() * size_of::<Vector<D>>()
            + self.shift_table.capacity() * size_of::<Vector<D>>()
            + self.half_split.heap_bytes()
    }

    /// The largest number of entries of any one particle.
    pub fn max_neighbours(&self) -> usize {
        self.rows.iter().map(|r| r.len as usize).max().unwrap_or(0)
    }

    /// Forces a rebuild at the next [`ensure`](Self::ensure) or [`maintain`](Self::maintain).
    pub fn invalidate(&mut self) {
        self.built = false;
    }

    /// Entries of particle `i`: each a neighbour index and its image-shift index, read with
    /// [`split_entry`].
    #[inline(always)]
    pub fn entries(&self, i: usize) -> &[u32] {
        let row = self.rows[i];
        let block = &self.blocks[row.block as usize];
        let (a, b) = (row.offset as usize, (row.offset + row.len) as usize);
        &block.entries[a..b]
    }

    /// The image shifts that entries refer to by index.
    #[inline(always)]
    pub fn shift_table(&self) -> &[Vector<D>] {
        &self.shift_table
    }

    /// The neighbours of `i` as (index, shift) pairs, for tests and tools.
    pub fn neighbours_of(&self, i: usize) -> impl Iterator<Item = (usize, Vector<D>)> + '_ {
        self.entries(i).iter().map(move |&e| {
            let (j, s) = split_entry::<D>(e);
            (j, self.shift_table[s])
        })
    }

    /// The largest distance any particle has moved since the last build.
    pub fn max_displacement(&self, positions: &[Vector<D>]) -> f64 {
        if positions.len() != self.reference.len() {
            return f64::INFINITY;
        }
        positions
            .par_chunks(CHUNK)
            .zip(self.reference.par_chunks(CHUNK))
            .map(|(p, r)| p.iter().zip(r).map(|(a, b)| (a - b).norm_squared()).fold(0.0, f64::max))
            .reduce(|| 0.0, f64::max)
            .sqrt()
    }

    /// Whether some particle has moved more than half the skin since the last build.
    pub fn needs_rebuild(&self, positions: &[Vector<D>]) -> bool {
        if !self.built || positions.len() != self.reference.len() {
            return true;
        }
        let limit = 0.25 * self.skin * self.skin;
        positions
            .par_chunks(CHUNK)
            .zip(self.reference.par_chunks(CHUNK))
            .any(|(p, r)| p.iter().zip(r).any(|(a, b)| (a - b).norm_squared() > limit))
    }

    /// Rebuilds if needed, without touching the positions. Returns whether it rebuilt.
    pub fn ensure(&mut self, positions: &[Vector<D>], bx: &SimulationBox<D>) -> Result<bool> {
        if self.needs_rebuild(positions) {
            self.build(positions, bx)?;
            self.built_unwrapped = true;
            return Ok(true);
        }
        Ok(false)
    }

    /// At a step boundary: if a rebuild is due, or would be due within the next step at the
    /// rate particles moved during the last one, wraps positions into the periodic box and
    /// rebuilds. Rebuilding here a step early is what keeps [`ensure`](Self::ensure), which
    /// cannot wrap, from rebuilding in the middle of a step and then again here.
    /// Returns whether it rebuilt.
    pub fn maintain(&mut self, positions: &mut [Vector<D>], bx: &SimulationBox<D>) -> Result<bool> {
        self.maintain_with(positions, bx, |_, _| {})
    }

    /// [`maintain`](Self::maintain), calling `before_rebuild` with the list and the positions
    /// as they are (not yet wrapped) when it is about to rebuild: for what must be summed
    /// over the rows the last evaluation used (an observable kept for a sample).
    pub fn maintain_with(
        &mut self,
        positions: &mut [Vector<D>],
        bx: &SimulationBox<D>,
        before_rebuild: impl FnOnce(&Self, &[Vector<D>]),
    ) -> Result<bool> {
        let moved = self.max_displacement(positions);
        let growth = (moved - self.last_displacement).max(0.0);
        self.last_displacement = moved;
        if !self.built || self.built_unwrapped || moved + 1.5 * growth > 0.5 * self.skin {
            before_rebuild(self, positions);
            positions.par_iter_mut().for_each(|x| bx.wrap(x));
            self.build(positions, bx)?;
            self.built_unwrapped = false;
            self.last_displacement = 0.0;
            return Ok(true);
        }
        Ok(false)
    }

    /// Builds the list from scratch.
    ///
    /// Works cell by cell: the particles of a cell's stencil are gathered once into a
    /// contiguous buffer, which every particle of the cell then scans. Rows stay where
    /// they were written, in cell order in their block; each particle's [`RowRef`] finds
    /// its own. Each row's entries are in the same order as ever, so no sum changes.
    pub fn build(&mut self, positions: &[Vector<D>], bx: &SimulationBox<D>) -> Result<()> {
        let n = positions.len();
        let most = max_particles(D);
        if n > most {
            return Err(CoreError::invalid(
                "particles",
                format!(
                    "at most {most} particles in one {D}D neighbour list (an entry is a u32 holding the index and a {}-bit image-shift code), got {n}",
                    shift_bits(D)
                ),
            ));
        }
        let reach = self.cutoff + self.skin;
        let grid = CellGrid::new(positions, bx, reach)?;
        let binned = grid.bin(positions);
        self.shift_table = shift_table(bx);
        // A reach below 1e-154 squares to zero; the smallest normal instead keeps the pairs
        // whose squared distance underflows too (coincident particles).
        let reach2 = (reach * reach).max(f64::MIN_POSITIVE);
        let kind = self.kind;
        let periodic: [bool; D] = std::array::from_fn(|a| bx.is_periodic(a));
        let lengths = *bx.lengths();
        let half_lengths = lengths * 0.5;
        let ncells = binned.cell_start.len() - 1;
        self.blocks.resize_with(ncells.div_ceil(CELL_CHUNK), Block::default);
        self.blocks.par_iter_mut().enumerate().for_each(|(b, out)| {
            out.rows.clear();
            out.entries.clear();
            let mut cand_index: Vec<u32> = Vec::with_capacity(256);
            let mut cand_pos: Vec<Vector<D>> = Vec::with_capacity(256);
            let mut cand_own: Vec<bool> = Vec::with_capacity(256);
            let mut row: Vec<u32> = Vec::new();
            for c in b * CELL_CHUNK..((b + 1) * CELL_CHUNK).min(ncells) {
                let members = &binned.members[binned.cell_start[c]..binned.cell_start[c + 1]];
                if members.is_empty() {
                    continue;
                }
                cand_index.clear();
                cand_pos.clear();
                cand_own.clear();
                // A half list scans the half stencil: its own cell and the neighbour cells
                // after it in the grid's linear order. Each pair of distinct cells is then
                // scanned once, from the lower one; a pair within a cell once, under the
                // lower index.
                let lowest = if kind == ListKind::Half { c } else { 0 };
                grid.for_each_candidate(c, lowest, &binned, |j, own| {
                    // j < n <= max_particles(D) (checked above): shifted, it still fits.
                    cand_index.push((j as u32) << shift_bits(D));
                    cand_pos.push(positions[j]);
                    cand_own.push(own);
                });
                row.resize(cand_index.len(), 0);
                for &i in members {
                    let i = i as usize;
                    let xi = positions[i];
                    // Branch-free: every candidate is written, and the write position
                    // advances only for the ones kept (a distance test that fails a
                    // third of the time at random is a misprediction otherwise).
                    let mut kept = 0usize;
                    for ((&j, xj), &own) in cand_index.iter().zip(&cand_pos).zip(&cand_own) {
                        let j_index = (j >> shift_bits(D)) as usize;
                        let ordered = match kind {
                            ListKind::Half => !own | (j_index > i),
                            ListKind::Full => j_index != i,
                        };
                        let mut d = xi - xj;
                        let mut code = 0usize;
                        let mut stride = 1usize;
                        for a in 0..D {
                            // Positions are within a skin of the box, so one image shift
                            // either way is all there is.
                            let mut s = 1usize;
                            if periodic[a] {
                                if d[a] > half_lengths[a] {
                                    d[a] -= lengths[a];
                                    s = 0;
                                } else if d[a] < -half_lengths[a] {
                                    d[a] += lengths[a];
                                    s = 2;
                                }
                            }
                            code += s * stride;
                            stride *= 3;
                        }
                        // code < 3^D < 2^shift_bits(D).
                        row[kept] = j | code as u32;
                        kept += usize::from(ordered & (d.norm_squared() < reach2));
                    }
                    out.entries.extend_from_slice(&row[..kept]);
                    // i < n <= MAX_INDEX (checked above), and a row holds fewer than n entries.
                    out.rows.push((i as u32, kept as u32));
                }
            }
            // Growth by doubling can leave a block holding twice what it needs, and a block
            // keeps its capacity from build to build: give back all but a 64th of slack (a
            // block that grows by more than that at the next build grows its storage again).
            out.entries.shrink_to(out.entries.len() + out.entries.len() / 64);
            out.rows.shrink_to(out.rows.len() + out.rows.len() / 64);
        });

        self.rows.clear();
        self.rows.resize(n, RowRef::default());
        for (b, block) in self.blocks.iter().enumerate() {
            let mut offset = 0u32;
            for &(i, len) in &block.rows {
                // Wrapping only if the whole list overflows u32, which is refused below
                // before any row is read. b < ncells <= the particles' cells, a u32.
                self.rows[i as usize] = RowRef { block: b as u32, offset, len };
                offset = offset.wrapping_add(len);
            }
        }
        match total_entries(self.rows.iter().map(|r| r.len)) {
            Ok(total) => self.entries = total,
            Err(e) => {
                self.built = false;
                return Err(e);
            }
        }
        if let Some(capacity) = self.capacity
            && let Some((particle, count)) =
                self.rows.iter().map(|r| r.len as usize).enumerate().find(|&(_, c)| c > capacity)
        {
            self.built = false;
            return Err(CoreError::NeighbourOverflow { particle, count, capacity });
        }
        if kind == ListKind::Half {
            let stride: usize = grid.counts[..D - 1].iter().product();
            let layers = grid.counts[D - 1];
            let layer_start: Vec<usize> = (0..=layers).map(|l| binned.cell_start[l * stride]).collect();
            self.half_split.build(binned.members, &layer_start, grid.periodic[D - 1]);
        }
        self.reference.clear();
        self.reference.extend_from_slice(positions);
        self.builds += 1;
        self.built = true;
        Ok(())
    }
}

/// The total of the rows' entries, which must fit the `u32` the rows are indexed by.
fn total_entries(counts: impl Iterator<Item = u32>) -> Result<usize> {
    let mut running = 0u32;
    for (i, c) in counts.enumerate() {
        running = running.checked_add(c).ok_or_else(|| {
            CoreError::invalid(
                "neighbour list entries",
                format!(
                    "at most {MAX_INDEX} entries in one list (rows are indexed by u32), but particles 0..={i} already hold more; use fewer particles or a smaller cutoff + skin"
                ),
            )
        })?;
    }
    Ok(running as usize)
}

/// The 3^D image shifts, indexed by `sum_a (s_a + 1) 3^a` with `s_a` in {-1, 0, 1}.
fn shift_table<const D: usize>(bx: &SimulationBox<D>) -> Vec<Vector<D>> {
    let count = 3usize.pow(D as u32);
    (0..count)
        .map(|mut code| {
            let mut v = Vector::<D>::zeros();
            for a in 0..D {
                let s = (code % 3) as f64 - 1.0;
                code /= 3;
                v[a] = s * bx.lengths()[a];
            }
            v
        })
        .collect()
}

/// A regular grid of cells at least `reach` wide, over the box on periodic axes and over the
/// particles' extent elsewhere.
#[derive(Debug)]
struct CellGrid<const D: usize> {
    lower: Vector<D>,
    inv_width: Vector<D>,
    counts: [usize; D],
    periodic: [bool; D],
}

#[derive(Debug)]
struct Binned {
    cell_start: Vec<usize>,
    /// The particles in cell order.
    members: Vec<u32>,
}

impl<const D: usize> CellGrid<D> {
    fn new(positions: &[Vector<D>], bx: &SimulationBox<D>, reach: f64) -> Result<Self> {
        let limit = positions.len().saturating_mul(4).max(64);
        let mut lower = Vector::<D>::zeros();
        let mut inv_width = Vector::<D>::zeros();
        let mut counts = [1usize; D];
        let mut periodic = [false; D];
        for a in 0..D {
            let (lo, extent) = if bx.is_periodic(a) {
                let l = bx.lengths()[a];
                if l < 2.0 * reach {
                    return Err(CoreError::invalid(
                        format!("box.lengths[{a}]"),
                        format!(
                            "at least twice the neighbour-list radius (cutoff + skin = {reach}) on a periodic axis, so that each pair has one nearest image; got {l}"
                        ),
                    ));
                }
                periodic[a] = true;
                (bx.lower()[a], l)
            } else {
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for x in positions {
                    lo = lo.min(x[a]);
                    hi = hi.max(x[a]);
                }
                if positions.is_empty() {
                    (lo, hi) = (0.0, 0.0);
                }
                if !(lo.is_finite() && hi.is_finite()) {
                    return Err(CoreError::invalid(
                        "positions",
                        format!("finite coordinates; axis {a} holds {lo}..{hi}"),
                    ));
                }
                (lo, (hi - lo).max(reach))
            };
            // Cells at least `reach` wide. A huge extent or a tiny reach can ask for more
            // cells than a usize holds: that count saturates at usize::MAX and is coarsened
            // below like any other.
            let cells = (extent / reach).floor();
            counts[a] = if cells >= usize::MAX as f64 { usize::MAX } else { (cells as usize).max(1) };
            lower[a] = lo;
            inv_width[a] = counts[a] as f64 / extent;
        }
        // An open axis can spread over a huge range (and a periodic one can be huge against
        // the reach); keep the grid no larger than the particle count by coarsening it, so
        // memory stays O(N). Halving keeps cells at least `reach` wide; the product
        // saturates rather than wraps, so an overflowing grid is coarsened too.
        while counts.iter().fold(1usize, |p, &c| p.saturating_mul(c)) > limit {
            let Some(a) = (0..D).max_by_key(|&a| counts[a]) else { break };
            let extent = counts[a] as f64 / inv_width[a];
            counts[a] = counts[a].div_ceil(2);
            inv_width[a] = counts[a] as f64 / extent;
        }
        Ok(Self { lower, inv_width, counts, periodic })
    }

    fn cell_coords(&self, x: &Vector<D>) -> [usize; D] {
        std::array::from_fn(|a| {
            let c = ((x[a] - self.lower[a]) * self.inv_width[a]).floor();
            let n = self.counts[a] as f64;
            let c = if self.periodic[a] { c - n * (c / n).floor() } else { c };
            c.clamp(0.0, n - 1.0) as usize
        })
    }

    fn linear(&self, coords: &[usize; D]) -> usize {
        let mut index = 0;
        for a in (0..D).rev() {
            index = index * self.counts[a] + coords[a];
        }
        index
    }

    fn bin(&self, positions: &[Vector<D>]) -> Binned {
        let ncells: usize = self.counts.iter().product();
        // Each particle's cell is computed twice (to count, then to fill) rather than kept:
        // an array of them would be a transient 4 B per particle at every build, on top of
        // the list.
        let cell = |x: &Vector<D>| self.linear(&self.cell_coords(x));
        let mut cell_start = vec![0usize; ncells + 1];
        for x in positions {
            cell_start[cell(x) + 1] += 1;
        }
        for c in 0..ncells {
            cell_start[c + 1] += cell_start[c];
        }
        let mut fill = cell_start.clone();
        let mut members = vec![0u32; positions.len()];
        for (i, x) in positions.iter().enumerate() {
            let c = cell(x);
            // i < n <= max_particles(D) (checked by the list's build).
            members[fill[c]] = i as u32;
            fill[c] += 1;
        }
        Binned { cell_start, members }
    }

    /// Calls `visit(j, own)` for every particle `j` in the cells adjacent to `cell` (itself
    /// included, `own` for its particles) whose linear index is at least `lowest`, each cell
    /// once even when a periodic axis has fewer than three cells.
    fn for_each_candidate(&self, cell: usize, lowest: usize, binned: &Binned, mut visit: impl FnMut(usize, bool)) {
        let mut coords = [0usize; D];
        let mut rest = cell;
        for a in 0..D {
            coords[a] = rest % self.counts[a];
            rest /= self.counts[a];
        }
        let mut offsets: [[usize; 3]; D] = [[0; 3]; D];
        let mut lens = [0usize; D];
        for a in 0..D {
            let n = self.counts[a] as isize;
            let c = coords[a] as isize;
            let mut list = [0usize; 3];
            let mut len = 0;
            for delta in -1isize..=1 {
                let mut k = c + delta;
                if self.periodic[a] {
                    k = k.rem_euclid(n);
                } else if k < 0 || k >= n {
                    continue;
                }
                let k = k as usize;
                if !list[..len].contains(&k) {
                    list[len] = k;
                    len += 1;
                }
            }
            offsets[a] = list;
            lens[a] = len;
        }
        let total: usize = lens.iter().product();
        for mut combo in 0..total {
            let mut target = [0usize; D];
            for a in 0..D {
                target[a] = offsets[a][combo % lens[a]];
                combo /= lens[a];
            }
            let t = self.linear(&target);
            if t < lowest {
                continue;
            }
            for &j in &binned.members[binned.cell_start[t]..binned.cell_start[t + 1]] {
                visit(j as usize, t == cell);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every index a list may hold, with every image-shift code, comes back out of its
    /// entry, in 1 to 5 dimensions; and the shift bits are the fewest that hold 3^D codes.
    #[test]
    fn an_entry_holds_any_index_with_any_shift_code() {
        fn check<const D: usize>() {
            let codes = 3usize.pow(D as u32);
            let bits = shift_bits(D);
            assert!(codes - 1 < 1 << bits && codes - 1 >= 1 << (bits - 1), "D = {D}: {bits} bits");
            assert_eq!(max_particles(D), (u32::MAX >> bits) as usize);
            for j in [0, 1, 12_345, max_particles(D) / 2, max_particles(D) - 1] {
                for code in 0..codes {
                    let entry = ((j as u32) << bits) | code as u32;
                    assert_eq!(split_entry::<D>(entry), (j, code), "D = {D}");
                }
            }
        }
        check::<1>();
        check::<2>();
        check::<3>();
        check::<4>();
        check::<5>();
        assert_eq!((shift_bits(2), shift_bits(3)), (4, 5));
    }

    #[test]
    fn total_entries_is_the_sum_of_the_rows() -> Result<()> {
        assert_eq!(total_entries([3, 0, 5, 1].into_iter())?, 9);
        assert_eq!(total_entries([].into_iter())?, 0);
        Ok(())
    }

    #[test]
    fn more_entries_than_a_u32_indexes_is_an_error_not_a_wrap() {
        assert!(total_entries([u32::MAX, 0].into_iter()).is_ok(), "exactly u32::MAX entries fit");
        let err = total_entries([7, u32::MAX - 8, 1, 1].into_iter()).expect_err("overflows u32");
        let text = err.to_string();
        assert!(text.contains("neighbour list entries") && text.contains("0..=3"), "{text}");
    }
}
