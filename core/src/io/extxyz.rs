//! Extended XYZ, written at full precision and read back with every count, column and number
//! checked.
//!
//! What the writer puts in each frame, and who reads what:
//!
//! | column / field | ours | ASE | OVITO |
//! |---|---|---|---|
//! | `type` (labels `A`, `B`, ... by increasing mass) | ignored | `atoms.arrays["type"]` (symbols `X`) | Particle Type |
//! | `pos` | positions | positions | Position |
//! | `masses` | masses | masses | custom |
//! | `momenta` (`m v`) | velocities if no `velo` | momenta | custom |
//! | `velo` | velocities, bit for bit | custom | Velocity |
//! | `density`, `specific_energy` | as stored | custom | custom |
//! | `mass` (the same as `masses`) | checked equal to `masses` | custom | Mass |
//! | `forces` (`m a`, trajectories) | ignored | forces | Force |
//! | `Lattice`, `Origin`, `pbc` | the box | cell, pbc | cell, origin, pbc |
//! | `boundaries` | the box's boundary kinds | `info` | attribute |
//! | `Time`, `Step` | state time and step | `info` | attributes |
//!
//! Numbers are printed in Rust's shortest round-trip form, so they read back bit for bit. The
//! reader also takes the names older files used (`species`, `vel`, `velocities`, `mass`),
//! trusts no count for an allocation, and checks that each frame has exactly as many particle
//! lines as its count says.

use super::FRAME_PIECE;
use crate::error::{CoreError, Result};
use crate::geometry::{Boundary, SimulationBox};
use crate::state::ParticleState;
use crate::vector::Vector;
use std::fmt::Write as _;
use std::io::BufRead;
use std::path::Path;

/// The columns every frame has, in order (`forces:R:3` follows when accelerations are given).
/// `masses` is ASE's name and `mass` OVITO's: neither reads the other's, so the mass is
/// written twice.
const PROPERTIES: &str = "type:S:1:pos:R:3:masses:R:1:momenta:R:3:velo:R:3:density:R:1:specific_energy:R:1:mass:R:1";

/// Capacity reserved before any particle line has been read: a count from the file is a
/// claim, not a size to allocate.
const INITIAL_CAPACITY: usize = 1 << 12;

/// The `type` label of the `k`-th distinct mass (0-based, increasing): `A` ... `Z`, then `T27`,
/// `T28`, ... (never a token that parses as a number, so numeric readers skip it).
pub fn type_label(k: usize) -> String {
    match u8::try_from(k) {
        Ok(k) if k < 26 => char::from(b'A' + k).to_string(),
        _ => format!("T{}", k + 1),
    }
}

/// Per particle, the index of its mass among the distinct masses in increasing order.
fn mass_ranks(masses: &[f64]) -> Vec<usize> {
    let first = masses.first().copied().unwrap_or(0.0);
    if masses.iter().all(|m| m.to_bits() == first.to_bits()) {
        return vec![0; masses.len()];
    }
    let mut distinct = masses.to_vec();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup_by(|a, b| a.to_bits() == b.to_bits());
    masses.iter().map(|m| distinct.binary_search_by(|d| d.total_cmp(m)).unwrap_or(0)).collect()
}

/// The scene name of a boundary kind (the same words as a scene's `boundaries`).
fn boundary_name(b: Boundary) -> &'static str {
    match b {
        Boundary::Periodic => "periodic",
        Boundary::Open => "open",
        Boundary::Reflecting => "reflecting",
        Boundary::ReflectingLower => "reflecting-lower",
        Boundary::ReflectingUpper => "reflecting-upper",
    }
}

/// A boundary kind from its scene name, by the scene's own deserializer.
fn parse_boundary(word: &str) -> Option<Boundary> {
    serde_json::from_value(serde_json::Value::String(word.to_string())).ok()
}

/// Cell and periodicity of a box as extended-XYZ header fields. 2D boxes get a unit third
/// cell vector, not periodic, so tools that need a 3x3 cell accept them.
fn cell_header<const D: usize>(bx: &SimulationBox<D>) -> (String, String) {
    let mut cell = [[0.0f64; 3]; 3];
    let mut pbc = ["F"; 3];
    for a in 0..3 {
        if a < D {
            cell[a][a] = bx.lengths()[a];
            if bx.is_periodic(a) {
                pbc[a] = "T";
            }
        } else {
            cell[a][a] = 1.0;
        }
    }
    let lattice = cell.iter().flatten().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(" ");
    (lattice, pbc.join(" "))
}

/// One extended-XYZ frame (see the module documentation for its columns). Positions are
/// wrapped into the periodic box.
///
/// The `type` column labels particles by mass (`A` the lightest), so viewers tell species apart.
pub fn extxyz_frame<const D: usize>(state: &ParticleState<D>, bx: &SimulationBox<D>) -> String {
    extxyz_frame_with_forces(state, bx, None)
}

/// An extended-XYZ frame with a `forces` column (`m a`, which ASE reads as the forces and
/// OVITO as Force) when accelerations are given.
pub fn extxyz_frame_with_forces<const D: usize>(
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
    accelerations: Option<&[Vector<D>]>,
) -> String {
    let mut out = String::with_capacity(state.len() * 200 + 300);
    let written: Result<()> = write_extxyz_frame(state, bx, accelerations, |text| {
        out.push_str(text);
        Ok(())
    });
    // The sink above never fails.
    let _ = written;
    out
}

/// [`extxyz_frame_with_forces`]'s text handed to `sink` a piece at a time (the header, then
/// [`FRAME_PIECE`] particles per piece), so that a frame of a large system is written to its
/// file without ever being held whole (200 B per particle).
pub fn write_extxyz_frame<const D: usize>(
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
    accelerations: Option<&[Vector<D>]>,
    mut sink: impl FnMut(&str) -> Result<()>,
) -> Result<()> {
    let (lattice, pbc) = cell_header(bx);
    let lo = bx.lower();
    let origin = (0..3).map(|a| format!("{:?}", if a < D { lo[a] } else { 0.0 })).collect::<Vec<_>>().join(" ");
    let boundaries = bx.boundaries().iter().map(|&b| boundary_name(b)).collect::<Vec<_>>().join(" ");
    let ranks = mass_ranks(&state.masses);
    let labels: Vec<String> = (0..=ranks.iter().copied().max().unwrap_or(0)).map(type_label).collect();
    let mut out = String::with_capacity(state.len().min(FRAME_PIECE) * 200 + 300);
    let _ = writeln!(out, "{}", state.len());
    let _ = writeln!(
        out,
        "Lattice=\"{lattice}\" Origin=\"{origin}\" Properties={PROPERTIES}{} Time={:?} Step={} pbc=\"{pbc}\" boundaries=\"{boundaries}\"",
        if accelerations.is_some() { ":forces:R:3" } else { "" },
        state.time,
        state.step
    );
    for i in 0..state.len() {
        let mut x = state.positions[i];
        bx.wrap(&mut x);
        let v = state.velocities[i];
        let m = state.masses[i];
        out.push_str(&labels[ranks[i]]);
        for a in 0..3 {
            let _ = write!(out, " {:?}", if a < D { x[a] } else { 0.0 });
        }
        let _ = write!(out, " {m:?}");
        for a in 0..3 {
            let _ = write!(out, " {:?}", if a < D { m * v[a] } else { 0.0 });
        }
        for a in 0..3 {
            let _ = write!(out, " {:?}", if a < D { v[a] } else { 0.0 });
        }
        let _ = write!(out, " {:?} {:?} {m:?}", state.density[i], state.specific_energy[i]);
        if let Some(acc) = accelerations {
            for a in 0..3 {
                let _ = write!(out, " {:?}", if a < D { m * acc[i][a] } else { 0.0 });
            }
        }
        out.push('\n');
        if (i + 1) % FRAME_PIECE == 0 {
            sink(&out)?;
            out.clear();
        }
    }
    sink(&out)
}

/// What an extended-XYZ frame holds, as read back.
#[derive(Clone, Debug)]
pub struct ExtxyzFrame<const D: usize> {
    /// The state (density and specific energy as stored, zero where absent).
    pub state: ParticleState<D>,
    /// Cell lengths (diagonal cells only) and periodicity, if the header had them.
    pub cell: Option<(Vector<D>, [bool; D])>,
    /// The `Origin` field, if present.
    pub origin: Option<Vector<D>>,
    /// The `boundaries` field (one kind per axis), if present: what `pbc` cannot say (walls).
    pub boundaries: Option<[Boundary; D]>,
    /// Whether the file gave masses.
    pub has_masses: bool,
    /// Whether the file gave velocities (`velo`, `vel`, `velocities` or `momenta`).
    pub has_velocities: bool,
}

impl<const D: usize> ExtxyzFrame<D> {
    /// The box the frame's header describes, or `None` without a `Lattice`. Its boundaries are
    /// the `boundaries` field's where the file has one (walls survive a round trip), else
    /// periodic where `pbc` says `T` and open elsewhere.
    pub fn simulation_box(&self) -> Result<Option<SimulationBox<D>>> {
        let Some((lengths, pbc)) = self.cell else { return Ok(None) };
        let lower = self.origin.unwrap_or_else(Vector::<D>::zeros);
        let boundaries = self
            .boundaries
            .unwrap_or_else(|| std::array::from_fn(|a| if pbc[a] { Boundary::Periodic } else { Boundary::Open }));
        SimulationBox::new(lower, lengths, boundaries).map(Some)
    }
}

/// Reads the first frame of an extended-XYZ file, reading no further than the line after it
/// (which must be the end of the file or the next frame's count).
pub fn read_extxyz<const D: usize>(path: impl AsRef<Path>) -> Result<ExtxyzFrame<D>> {
    let mut reader = ExtxyzReader::<D, _>::open(path)?;
    first_frame(&mut reader)
}

/// Parses the first frame of extended-XYZ text; `name` is used in error messages.
pub fn parse_extxyz<const D: usize>(text: &str, name: &str) -> Result<ExtxyzFrame<D>> {
    let mut reader = ExtxyzReader::<D, _>::new(text.as_bytes(), name);
    first_frame(&mut reader)
}

fn first_frame<const D: usize, R: BufRead>(reader: &mut ExtxyzReader<D, R>) -> Result<ExtxyzFrame<D>> {
    let frame =
        reader.next_frame()?.ok_or_else(|| reader.error(1, "empty file: expected the particle count".into()))?;
    reader.check_next_starts_a_frame()?;
    Ok(frame)
}

/// Parses every frame of extended-XYZ text (at least one).
pub fn parse_extxyz_frames<const D: usize>(text: &str, name: &str) -> Result<Vec<ExtxyzFrame<D>>> {
    all_frames(ExtxyzReader::<D, _>::new(text.as_bytes(), name))
}

/// Reads every frame of an extended-XYZ file (at least one).
pub fn read_extxyz_frames<const D: usize>(path: impl AsRef<Path>) -> Result<Vec<ExtxyzFrame<D>>> {
    all_frames(ExtxyzReader::<D, _>::open(path)?)
}

fn all_frames<const D: usize, R: BufRead>(mut reader: ExtxyzReader<D, R>) -> Result<Vec<ExtxyzFrame<D>>> {
    let mut frames = Vec::new();
    while let Some(frame) = reader.next_frame()? {
        frames.push(frame);
    }
    if frames.is_empty() {
        return Err(reader.error(1, "empty file: expected the particle count".into()));
    }
    Ok(frames)
}

/// Frame `index` of a trajectory (negative counts from the end: -1 is the last) and the number
/// of frames; `field` names the index in errors (`--frame` on the command line). Every frame is read and checked; only the one asked for (and, for a negative
/// index, at most the last few) is kept in memory.
pub fn read_extxyz_frame_at<const D: usize>(
    path: impl AsRef<Path>,
    index: i64,
    field: &str,
) -> Result<(ExtxyzFrame<D>, usize)> {
    /// Up to this many frames from the end are kept in a ring while reading; further back,
    /// the file is read twice (counted, then read up to the frame).
    const RING: u64 = 64;
    let path = path.as_ref();
    let out_of_range = |count: usize| {
        CoreError::invalid(
            field,
            format!("a frame in 0..{count} (or -1 for the last) of {}, got {index}", path.display()),
        )
    };
    let empty = |reader: &ExtxyzReader<D, _>| reader.error(1, "empty file: expected the particle count".into());
    let from_end = if index < 0 { Some(index.unsigned_abs()) } else { None };
    let mut reader = ExtxyzReader::<D, _>::open(path)?;
    let mut count: usize = 0;
    match from_end {
        Some(back) if back <= RING => {
            let mut ring = std::collections::VecDeque::new();
            while let Some(frame) = reader.next_frame()? {
                ring.push_back(frame);
                if ring.len() as u64 > back {
                    ring.pop_front();
                }
                count += 1;
            }
            match ring.pop_front() {
                Some(frame) if ring.len() as u64 + 1 == back => Ok((frame, count)),
                _ if count == 0 => Err(empty(&reader)),
                _ => Err(out_of_range(count)),
            }
        }
        _ => {
            let wanted = match from_end {
                Some(back) => {
                    while reader.next_frame()?.is_some() {
                        count += 1;
                    }
                    match (count as u64).checked_sub(back) {
                        Some(k) => k,
                        None if count == 0 => return Err(empty(&reader)),
                        None => return Err(out_of_range(count)),
                    }
                }
                None => index.unsigned_abs(),
            };
            if from_end.is_some() {
                reader = ExtxyzReader::<D, _>::open(path)?;
            }
            let mut found = None;
            let mut k: u64 = 0;
            while let Some(frame) = reader.next_frame()? {
                if k == wanted {
                    found = Some(frame);
                }
                k += 1;
            }
            let total = usize::try_from(k).unwrap_or(usize::MAX);
            if total == 0 {
                return Err(empty(&reader));
            }
            found.map(|f| (f, total)).ok_or_else(|| out_of_range(total))
        }
    }
}

/// Frames of extended XYZ from any buffered source, one at a time: memory grows with the
/// frame being read, never with a count the file claims.
#[derive(Debug)]
pub struct ExtxyzReader<const D: usize, R> {
    source: R,
    name: String,
    /// Number of the last line read (1-based).
    line: usize,
    /// A line read ahead (the count of the next frame), with its number.
    pending: Option<(usize, String)>,
    /// Frames read so far.
    frames: usize,
    /// The count line and count of the last frame, for messages about what follows it.
    last_count: Option<(usize, usize)>,
    buffer: Vec<u8>,
}

impl<const D: usize> ExtxyzReader<D, std::io::BufReader<std::fs::File>> {
    /// A reader of the file at `path`.
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|e| CoreError::io(name.clone(), e))?;
        Ok(Self::new(std::io::BufReader::new(file), &name))
    }
}

impl<const D: usize, R: BufRead> Iterator for ExtxyzReader<D, R> {
    type Item = Result<ExtxyzFrame<D>>;

    fn next(&mut self) -> Option<Self::Item> {
        self.next_frame().transpose()
    }
}

/// The columns of a frame the reader uses, from its `Properties`.
struct Columns {
    width: usize,
    pos: Column,
    masses: Option<Column>,
    mass_alias: Option<Column>,
    velocity: Option<Column>,
    momenta: Option<Column>,
    density: Option<Column>,
    energy: Option<Column>,
}

#[derive(Clone, Debug)]
struct Column {
    name: String,
    kind: char,
    offset: usize,
    count: usize,
}

/// One `key=value` of a comment line.
struct HeaderField {
    key: String,
    value: String,
    /// False when a quoted value runs to the end of the line without its closing quote.
    closed: bool,
}

/// Splits an extended-XYZ comment line into key=value pairs (values may be quoted; a key
/// without `=` is a flag, `T`).
fn header_fields(line: &str) -> Vec<HeaderField> {
    let mut fields = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        while chars.peek().is_some_and(|c| c.is_whitespace()) {
            chars.next();
        }
        let mut key = String::new();
        while let Some(&c) = chars.peek() {
            if c == '=' || c.is_whitespace() {
                break;
            }
            key.push(c);
            chars.next();
        }
        if key.is_empty() && chars.peek() != Some(&'=') {
            break;
        }
        let mut value = String::new();
        let mut closed = true;
        if chars.peek() == Some(&'=') {
            chars.next();
            if chars.peek() == Some(&'"') {
                chars.next();
                closed = false;
                for c in chars.by_ref() {
                    if c == '"' {
                        closed = true;
                        break;
                    }
                    value.push(c);
                }
            } else {
                while let Some(&c) = chars.peek() {
                    if c.is_whitespace() {
                        break;
                    }
                    value.push(c);
                    chars.next();
                }
            }
        } else {
            value.push('T');
        }
        fields.push(HeaderField { key, value, closed });
    }
    fields
}

/// The header keys the reader uses; each may appear once.
const KNOWN_KEYS: [&str; 7] = ["Lattice", "Origin", "Properties", "pbc", "boundaries", "Time", "Step"];

/// What a frame's comment line says.
struct Header<const D: usize> {
    columns: Columns,
    cell: Option<(Vector<D>, [bool; D])>,
    origin: Option<Vector<D>>,
    boundaries: Option<[Boundary; D]>,
    time: f64,
    step: u64,
}

impl<const D: usize, R: BufRead> ExtxyzReader<D, R> {
    /// A reader of `source`; `name` names it in errors.
    pub fn new(source: R, name: &str) -> Self {
        Self { source, name: name.to_string(), line: 0, pending: None, frames: 0, last_count: None, buffer: Vec::new() }
    }

    fn error(&self, line: usize, message: String) -> CoreError {
        let message = if self.frames > 0 { format!("frame {}: {message}", self.frames) } else { message };
        CoreError::parse(&self.name, Some(line), message)
    }

    /// The next line (without its ending) and its number, or `None` at the end.
    fn next_line(&mut self) -> Result<Option<(usize, String)>> {
        if let Some(pending) = self.pending.take() {
            return Ok(Some(pending));
        }
        self.buffer.clear();
        let read = self
            .source
            .read_until(b'\n', &mut self.buffer)
            .map_err(|e| CoreError::io(format!("{}:{}", self.name, self.line + 1), e))?;
        if read == 0 {
            return Ok(None);
        }
        self.line += 1;
        if self.buffer.last() == Some(&b'\n') {
            self.buffer.pop();
            if self.buffer.last() == Some(&b'\r') {
                self.buffer.pop();
            }
        }
        match std::str::from_utf8(&self.buffer) {
            Ok(text) => Ok(Some((self.line, text.to_string()))),
            Err(e) => Err(self.error(
                self.line,
                format!("expected UTF-8 text, found an invalid byte at column {}", e.valid_up_to() + 1),
            )),
        }
    }

    /// The next line that is not blank (frames may be separated by blank lines).
    fn next_nonblank_line(&mut self) -> Result<Option<(usize, String)>> {
        while let Some((number, text)) = self.next_line()? {
            if !text.trim().is_empty() {
                return Ok(Some((number, text)));
            }
        }
        Ok(None)
    }

    /// After the first frame: the file must end or go on with another frame's count.
    fn check_next_starts_a_frame(&mut self) -> Result<()> {
        if let Some((number, text)) = self.next_nonblank_line()? {
            if text.trim().parse::<usize>().is_err() {
                return Err(self.more_lines_than_counted(number, &text));
            }
            self.pending = Some((number, text));
        }
        Ok(())
    }

    fn more_lines_than_counted(&self, number: usize, text: &str) -> CoreError {
        let columns = text.split_whitespace().count();
        let message = match self.last_count {
            Some((count_line, n)) => format!(
                "expected the end of the file or the next frame's particle count, found a line of {columns} columns: the count on line {count_line} says {n} particles, but more particle lines follow"
            ),
            None => format!("expected a frame's particle count, found {:?}", text.trim()),
        };
        CoreError::parse(&self.name, Some(number), message)
    }

    /// Reads the next frame, or `None` at the end of the source.
    pub fn next_frame(&mut self) -> Result<Option<ExtxyzFrame<D>>> {
        let Some((count_line, text)) = self.next_nonblank_line()? else { return Ok(None) };
        let n: usize = match text.trim().parse() {
            Ok(n) => n,
            Err(_) if self.last_count.is_some() && text.split_whitespace().count() > 1 => {
                return Err(self.more_lines_than_counted(count_line, &text));
            }
            Err(_) => {
                let found = text.trim();
                let hint = if found.chars().all(|c| c.is_ascii_digit()) && !found.is_empty() {
                    format!(" ({found} does not fit in {} bits)", usize::BITS)
                } else {
                    String::new()
                };
                return Err(self.error(
                    count_line,
                    format!("expected the particle count (a whole number alone on its line), found {found:?}{hint}"),
                ));
            }
        };
        if n == 0 {
            return Err(self.error(count_line, "a frame needs at least one particle, the count is 0".into()));
        }
        let Some((header_line, header)) = self.next_line()? else {
            return Err(self.error(count_line + 1, "missing the comment (header) line after the particle count".into()));
        };
        let header = self.parse_header(&header, header_line)?;
        let columns = &header.columns;

        let capacity = n.min(INITIAL_CAPACITY);
        let mut positions = Vec::with_capacity(capacity);
        let mut masses = Vec::with_capacity(capacity);
        let mut velocities = Vec::with_capacity(capacity);
        let mut density = Vec::with_capacity(capacity);
        let mut energy = Vec::with_capacity(capacity);
        for k in 0..n {
            let Some((line_no, line)) = self.next_line()? else {
                return Err(self.error(
                    self.line + 1,
                    format!("the file ends after {k} of the {n} particle lines that the count on line {count_line} announces"),
                ));
            };
            let tokens: Vec<&str> = line.split_whitespace().collect();
            if tokens.len() != columns.width {
                let hint = if tokens.len() == 1 && tokens[0].parse::<usize>().is_ok() {
                    format!(
                        "; it looks like the next frame's count: the count on line {count_line} says {n} particles, but only {k} particle lines follow it"
                    )
                } else {
                    String::new()
                };
                return Err(self.error(
                    line_no,
                    format!("expected {} columns as Properties says, found {}{hint}", columns.width, tokens.len()),
                ));
            }
            let real = |col: &Column, c: usize| -> Result<f64> {
                let t = tokens[col.offset + c];
                let which = if col.count > 1 { format!(" (component {})", c + 1) } else { String::new() };
                let name = &col.name;
                let x: f64 = t
                    .parse()
                    .map_err(|_| self.error(line_no, format!("{name}: expected a number, found {t:?}{which}")))?;
                if !x.is_finite() {
                    return Err(self.error(line_no, format!("{name}: expected a finite number, found {t}{which}")));
                }
                Ok(x)
            };
            // A D-dimensional vector; the components a D-dimensional state has no room for
            // must be zero (else the file is of a higher dimension).
            let vector = |col: &Column| -> Result<Vector<D>> {
                let mut v = Vector::<D>::zeros();
                for c in 0..col.count {
                    let x = real(col, c)?;
                    if c < D {
                        v[c] = x;
                    } else if x != 0.0 {
                        return Err(self.error(
                            line_no,
                            format!(
                                "{} component {} is {x}, but a {D}D state needs it to be 0: is this a file of a higher dimension?",
                                col.name,
                                c + 1
                            ),
                        ));
                    }
                }
                Ok(v)
            };
            positions.push(vector(&columns.pos)?);
            let m = match (&columns.masses, &columns.mass_alias) {
                (Some(c), alias) => {
                    let m = real(c, 0)?;
                    if let Some(a) = alias {
                        let other = real(a, 0)?;
                        if other.to_bits() != m.to_bits() {
                            return Err(self.error(
                                line_no,
                                format!("{} and {} differ ({m} and {other}): one mass per particle", c.name, a.name),
                            ));
                        }
                    }
                    m
                }
                (None, Some(a)) => real(a, 0)?,
                (None, None) => 1.0,
            };
            if m < f64::MIN_POSITIVE {
                return Err(self.error(
                    line_no,
                    format!(
                        "masses: expected a mass > 0 (at least {:e}, the smallest normal double), found {m}",
                        f64::MIN_POSITIVE
                    ),
                ));
            }
            masses.push(m);
            let v = if let Some(c) = &columns.velocity {
                vector(c)?
            } else if let Some(c) = &columns.momenta {
                let v = vector(c)? / m;
                if v.iter().any(|x| !x.is_finite()) {
                    return Err(self.error(
                        line_no,
                        format!("momenta / masses: the velocity p / m overflows (m = {m}); give a velo column"),
                    ));
                }
                v
            } else {
                Vector::<D>::zeros()
            };
            velocities.push(v);
            density.push(match &columns.density {
                Some(c) => real(c, 0)?,
                None => 0.0,
            });
            energy.push(match &columns.energy {
                Some(c) => real(c, 0)?,
                None => 0.0,
            });
        }
        let mut state = ParticleState::new(positions, masses)?;
        state.velocities = velocities;
        state.density = density;
        state.specific_energy = energy;
        state.time = header.time;
        state.step = header.step;
        let columns = header.columns;
        self.frames += 1;
        self.last_count = Some((count_line, n));
        Ok(Some(ExtxyzFrame {
            state,
            cell: header.cell,
            origin: header.origin,
            boundaries: header.boundaries,
            has_masses: columns.masses.is_some() || columns.mass_alias.is_some(),
            has_velocities: columns.velocity.is_some() || columns.momenta.is_some(),
        }))
    }

    fn parse_header(&self, line: &str, number: usize) -> Result<Header<D>> {
        let err = |msg: String| self.error(number, msg);
        let fields = header_fields(line);
        for known in KNOWN_KEYS {
            let mut matching = fields.iter().filter(|f| f.key.eq_ignore_ascii_case(known));
            if let Some(field) = matching.next() {
                if !field.closed {
                    return Err(err(format!("the quoted value of {} has no closing quote", field.key)));
                }
                if matching.next().is_some() {
                    return Err(err(format!("{known} appears more than once in the header")));
                }
            }
        }
        let get = |k: &str| fields.iter().find(|f| f.key.eq_ignore_ascii_case(k)).map(|f| f.value.as_str());
        let numbers = |value: &str, what: &str, count: usize| -> Result<Vec<f64>> {
            let mut xs = Vec::with_capacity(count);
            for t in value.split_whitespace() {
                let x: f64 = t.parse().map_err(|_| err(format!("{what}: expected {count} numbers, found {t:?}")))?;
                if !x.is_finite() {
                    return Err(err(format!("{what}: expected finite numbers, found {t}")));
                }
                xs.push(x);
                if xs.len() > count {
                    break;
                }
            }
            if xs.len() != count {
                let found = value.split_whitespace().count();
                return Err(err(format!("{what}: expected {count} numbers, found {found}")));
            }
            Ok(xs)
        };

        let pbc = match get("pbc") {
            Some(p) => {
                let flags: Vec<&str> = p.split_whitespace().collect();
                if flags.len() != 3 {
                    return Err(err(format!("pbc: expected 3 flags (T or F, one per axis), found {:?}", p)));
                }
                let mut out = [true; 3];
                for (a, flag) in flags.iter().enumerate() {
                    out[a] = match *flag {
                        "T" | "True" | "true" | "1" => true,
                        "F" | "False" | "false" | "0" => false,
                        other => return Err(err(format!("pbc: expected T or F, found {other:?}"))),
                    };
                }
                out
            }
            None => [true; 3],
        };
        let cell = match get("Lattice") {
            Some(v) => {
                let m = numbers(v, "Lattice", 9)?;
                for a in 0..3 {
                    for b in 0..3 {
                        if a != b && m[3 * a + b] != 0.0 {
                            return Err(err("Lattice: only orthogonal (diagonal) cells are supported".into()));
                        }
                    }
                }
                for a in 0..D.min(3) {
                    if m[4 * a] <= 0.0 {
                        return Err(err(format!(
                            "Lattice: cell vector {} has length {}, expected a length > 0",
                            a + 1,
                            m[4 * a]
                        )));
                    }
                }
                if D > 3 {
                    return Err(err(format!("a {D}D state: extended XYZ has three axes")));
                }
                Some((Vector::<D>::from_fn(|a, _| m[4 * a]), std::array::from_fn(|a| pbc[a])))
            }
            None => None,
        };
        let origin = match get("Origin") {
            Some(v) => Some(crate::vector::from_slice::<D>(&numbers(v, "Origin", 3)?)),
            None => None,
        };
        let boundaries = match get("boundaries") {
            Some(v) => {
                let words: Vec<&str> = v.split_whitespace().collect();
                if words.len() != D {
                    return Err(err(format!(
                        "boundaries: expected {D} kinds, one per axis of a {D}D state, found {} ({v:?}): is this file of another dimension?",
                        words.len()
                    )));
                }
                let mut kinds = [Boundary::Periodic; D];
                for (a, word) in words.iter().enumerate() {
                    kinds[a] = parse_boundary(word).ok_or_else(|| {
                        err(format!(
                            "boundaries: expected periodic, open, reflecting, reflecting-lower or reflecting-upper, found {word:?}"
                        ))
                    })?;
                    if get("pbc").is_some() && (kinds[a] == Boundary::Periodic) != pbc[a] {
                        return Err(err(format!(
                            "boundaries says {word} on axis {} but pbc says {}: the two fields disagree",
                            a + 1,
                            if pbc[a] { "T" } else { "F" }
                        )));
                    }
                }
                Some(kinds)
            }
            None => None,
        };
        let time = match get("Time") {
            Some(t) => match t.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                _ => return Err(err(format!("Time: expected a finite number, found {t:?}"))),
            },
            None => 0.0,
        };
        let step = match get("Step") {
            Some(s) => s.parse().map_err(|_| err(format!("Step: expected a whole number >= 0, found {s:?}")))?,
            None => 0,
        };
        let columns = self.parse_properties(get("Properties").unwrap_or("species:S:1:pos:R:3"), number)?;
        Ok(Header { columns, cell, origin, boundaries, time, step })
    }

    fn parse_properties(&self, properties: &str, number: usize) -> Result<Columns> {
        let err = |msg: String| self.error(number, msg);
        let spec: Vec<&str> = properties.split(':').collect();
        if !spec.len().is_multiple_of(3) {
            return Err(err(format!("Properties: expected name:type:count triples, found {properties:?}")));
        }
        let mut columns: Vec<Column> = Vec::with_capacity(spec.len() / 3);
        let mut offset: usize = 0;
        for t in spec.chunks(3) {
            let name = t[0];
            if name.is_empty() {
                return Err(err(format!("Properties: a column without a name in {properties:?}")));
            }
            if columns.iter().any(|c| c.name == name) {
                return Err(err(format!("Properties: column {name:?} appears twice")));
            }
            let kind = match t[1] {
                "S" | "R" | "I" | "L" => t[1].chars().next().unwrap_or('S'),
                other => {
                    return Err(err(format!(
                        "Properties: the type of {name:?} must be S, R, I or L (string, real, integer, logical), found {other:?}"
                    )));
                }
            };
            let count: usize = t[2].parse().map_err(|_| {
                err(format!("Properties: the column count of {name:?} must be a whole number, found {:?}", t[2]))
            })?;
            if count == 0 {
                return Err(err(format!("Properties: the column count of {name:?} must be at least 1, found 0")));
            }
            columns.push(Column { name: name.to_string(), kind, offset, count });
            offset = offset.checked_add(count).ok_or_else(|| {
                err(format!("Properties: the column counts add up to more than {} columns", usize::MAX))
            })?;
        }
        let width = offset;
        let find = |names: &[&str]| names.iter().find_map(|n| columns.iter().find(|c| c.name == *n)).cloned();
        let numeric = |col: Option<Column>, least: usize, most: usize| -> Result<Option<Column>> {
            let Some(col) = col else { return Ok(None) };
            if !matches!(col.kind, 'R' | 'I') {
                return Err(err(format!(
                    "Properties: {} must be a real (R) column, found type {}",
                    col.name, col.kind
                )));
            }
            if col.count < least || col.count > most {
                let expected = if least == most { format!("{least}") } else { format!("{least} to {most}") };
                return Err(err(format!(
                    "Properties: {} must have {expected} components for a {D}D state, found {}",
                    col.name, col.count
                )));
            }
            Ok(Some(col))
        };
        let pos = numeric(find(&["pos"]), D, 3)?.ok_or_else(|| err("Properties has no pos column".into()))?;
        let masses = numeric(find(&["masses"]), 1, 1)?;
        let mass_alias = numeric(find(&["mass"]), 1, 1)?;
        let velocity = numeric(find(&["velo", "vel", "velocities"]), D, 3)?;
        let momenta = numeric(find(&["momenta"]), D, 3)?;
        let density = numeric(find(&["density"]), 1, 1)?;
        let energy = numeric(find(&["specific_energy"]), 1, 1)?;
        Ok(Columns { width, pos, masses, mass_alias, velocity, momenta, density, energy })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walled_state() -> (ParticleState<2>, SimulationBox<2>) {
        let bx = SimulationBox::<2>::new(
            Vector::<2>::new(-1.0, 0.5),
            Vector::<2>::new(10.0, 7.5),
            [Boundary::Periodic, Boundary::Reflecting],
        )
        .expect("valid");
        let mut s =
            ParticleState::new(vec![Vector::<2>::new(0.1, 0.7), Vector::<2>::new(8.9, 3.0 + 1e-13)], vec![1.3, 0.7])
                .expect("valid");
        s.velocities = vec![Vector::<2>::new(1.0 / 3.0, -2.0e-7), Vector::<2>::new(-0.25, 1e10)];
        s.density = vec![1.0 / 7.0, 2.5];
        s.time = 0.125;
        s.step = 12;
        (s, bx)
    }

    #[test]
    fn extxyz_round_trip_is_exact() {
        let (s, bx) = walled_state();
        let text = extxyz_frame(&s, &bx);
        let back: ExtxyzFrame<2> = parse_extxyz(&text, "t.xyz").expect("parses");
        assert_eq!(back.state, s);
        let (l, p) = back.cell.expect("cell");
        assert_eq!(l, *bx.lengths());
        assert_eq!(p, [true, false]);
        assert_eq!(back.simulation_box().expect("box"), Some(bx));
    }

    #[test]
    fn every_boundary_kind_survives_a_round_trip() {
        let kinds = [
            Boundary::Periodic,
            Boundary::Open,
            Boundary::Reflecting,
            Boundary::ReflectingLower,
            Boundary::ReflectingUpper,
        ];
        for &a in &kinds {
            assert_eq!(parse_boundary(boundary_name(a)), Some(a));
            for &b in &kinds {
                for &c in &kinds {
                    let bx = SimulationBox::<3>::new(Vector::<3>::zeros(), Vector::<3>::new(4.0, 5.0, 6.0), [a, b, c])
                        .expect("box");
                    let s = ParticleState::new(vec![Vector::<3>::new(1.0, 2.0, 3.0)], vec![1.0]).expect("state");
                    let back: ExtxyzFrame<3> = parse_extxyz(&extxyz_frame(&s, &bx), "b.xyz").expect("parses");
                    assert_eq!(back.boundaries, Some([a, b, c]));
                    assert_eq!(back.simulation_box().expect("box"), Some(bx));
                }
            }
        }
    }

    #[test]
    fn types_follow_increasing_mass() {
        assert_eq!(mass_ranks(&[1.3, 0.7, 1.3, 2.0]), [1, 0, 1, 2]);
        assert_eq!(mass_ranks(&[0.5; 3]), [0, 0, 0]);
        assert_eq!((type_label(0), type_label(25), type_label(26)), ("A".into(), "Z".into(), "T27".into()));
        let (s, bx) = walled_state();
        let text = extxyz_frame(&s, &bx);
        let labels: Vec<&str> = text.lines().skip(2).filter_map(|l| l.split_whitespace().next()).collect();
        assert_eq!(labels, ["B", "A"]);
    }

    #[test]
    fn old_column_names_still_load() {
        let text = "2\nLattice=\"4.0 0.0 0.0 0.0 4.0 0.0 0.0 0.0 1.0\" Properties=species:S:1:pos:R:3:masses:R:1:momenta:R:3:vel:R:3 pbc=\"T F F\"\n\
                    X 1.0 1.0 0.0 0.7 0.07 0.0 0.0 0.1 0.0 0.0\nX 2.0 3.0 0.0 0.5 0.0 0.5 0.0 0.0 1.0 0.0\n";
        let f: ExtxyzFrame<2> = parse_extxyz(text, "old.xyz").expect("parses");
        assert_eq!(f.state.masses, [0.7, 0.5]);
        assert_eq!(f.state.velocities[0], Vector::<2>::new(0.1, 0.0));
        assert_eq!(f.boundaries, None);
        let bx = f.simulation_box().expect("box").expect("a lattice");
        assert_eq!(*bx.boundaries(), [Boundary::Periodic, Boundary::Open]);
    }

    #[test]
    fn bad_number_names_line_and_column() {
        let text = "2\nProperties=species:S:1:pos:R:3\nX 0 0 0\nX 1 nan? 0\n";
        let e = parse_extxyz::<2>(text, "f.xyz").expect_err("must fail");
        let msg = e.to_string();
        assert!(msg.contains("f.xyz:4") && msg.contains("pos"), "{msg}");
    }

    #[test]
    fn nan_is_refused() {
        let text = "1\nProperties=species:S:1:pos:R:3\nX NaN 0 0\n";
        let msg = parse_extxyz::<2>(text, "f.xyz").expect_err("must fail").to_string();
        assert!(msg.contains("finite"), "{msg}");
    }

    #[test]
    fn frames_are_read_one_after_another_and_by_index() {
        let (mut s, bx) = walled_state();
        let mut text = extxyz_frame(&s, &bx);
        s.step = 13;
        text.push_str(&extxyz_frame(&s, &bx));
        let frames: Vec<ExtxyzFrame<2>> = parse_extxyz_frames(&text, "two.xyz").expect("parses");
        assert_eq!(frames.iter().map(|f| f.state.step).collect::<Vec<_>>(), [12, 13]);
        let dir = std::env::temp_dir().join(format!("isomorph-frames-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("two.xyz");
        std::fs::write(&path, &text).expect("write");
        for (index, step) in [(0, 12), (1, 13), (-1, 13), (-2, 12)] {
            let (f, count) = read_extxyz_frame_at::<2>(&path, index, "frame").expect("a frame");
            assert_eq!((f.state.step, count), (step, 2), "index {index}");
        }
        for index in [2, -3, i64::MIN, i64::MAX] {
            let e = read_extxyz_frame_at::<2>(&path, index, "frame").expect_err("out of range");
            assert!(e.to_string().contains("a frame in 0..2"), "{e}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
