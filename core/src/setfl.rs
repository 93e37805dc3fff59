//! LAMMPS `eam/alloy` potential files ("setfl", DYNAMO format) for one element, and the
//! interpolation LAMMPS applies to their tables.
//!
//! Layout (LAMMPS `pair_style eam/alloy` documentation):
//!
//! ```text
//! line 1-3   comments
//! line 4     Nelements Element1 ...          (here always "1 X")
//! line 5     Nrho drho Nr dr cutoff
//! line 6     Z mass lattice-constant lattice-type
//!            F(rho)  on Nrho points, rho = 0, drho, ..., (Nrho-1) drho
//!            f(r)    on Nr points,   r = 0, dr, ..., (Nr-1) dr       (density function)
//!            r*phi(r) on Nr points                                     (pair part)
//! ```
//!
//! Values are conventionally five to a line; the reader accepts any whitespace between them,
//! as LAMMPS does. `units lj` needs no `UNITS:` tag. LAMMPS's host density excludes the
//! atom's own contribution: `rho_bar_i = sum_{j != i} f(r_ij)`.
//!
//! [`LammpsSpline`] reproduces `PairEAM::interpolate` and the table look-ups of
//! `PairEAM::compute` (LAMMPS `src/MANYBODY/pair_eam.cpp`): a cubic Hermite interpolant per
//! interval whose node slopes are the fourth-order central difference
//! `(f[m-2] - f[m+2] + 8 (f[m+1] - f[m-1])) / 12` (second- and first-order at the two nodes at
//! each end), stored as seven coefficients per interval, the derivative being the exact
//! derivative of the cubic. Its error is `O(delta^4)` in values and `O(delta^3)` in
//! derivatives for smooth tables, exact for polynomials of degree <= 3 away from the ends.

use crate::error::{CoreError, Result};
use crate::io::write_file_atomically;
use std::fmt::Write as _;
use std::path::Path;

/// Fewest points a table may have (the end-point slope formulas need five).
pub const MIN_POINTS: usize = 5;

/// One element's `eam/alloy` tables and header.
#[derive(Clone, Debug, PartialEq)]
pub struct Setfl {
    /// The three comment lines.
    pub comments: [String; 3],
    /// Element name (line 4).
    pub element: String,
    /// Atomic number (line 6; LAMMPS ignores it).
    pub atomic_number: i64,
    /// Mass (line 6; LAMMPS sets the atom type's mass from it).
    pub mass: f64,
    /// Lattice constant (line 6; informational).
    pub lattice_constant: f64,
    /// Lattice type (line 6; informational).
    pub lattice_type: String,
    /// Spacing of the embedding table in host density.
    pub drho: f64,
    /// Spacing of the radial tables.
    pub dr: f64,
    /// Interaction cutoff.
    pub cutoff: f64,
    /// `F(k drho)`, `k = 0..Nrho`.
    pub embedding: Vec<f64>,
    /// Density function `f(k dr)`, `k = 0..Nr`.
    pub density: Vec<f64>,
    /// Pair part `r phi(r)` at `r = k dr`, `k = 0..Nr`.
    pub r_phi: Vec<f64>,
}

/// One element of an `eam/alloy` file: its header line and its own tables.
#[derive(Clone, Debug, PartialEq)]
pub struct SetflElement {
    /// The element's name (line 4).
    pub name: String,
    /// Atomic number (LAMMPS ignores it).
    pub atomic_number: i64,
    /// Mass (LAMMPS sets the atom type's mass from it).
    pub mass: f64,
    /// Lattice constant (informational).
    pub lattice_constant: f64,
    /// Lattice type (informational).
    pub lattice_type: String,
    /// `F(k drho)` of this element.
    pub embedding: Vec<f64>,
    /// The density function `f(k dr)` this element's atoms contribute.
    pub density: Vec<f64>,
}

/// The spacings and cutoff an `eam/alloy` file shares between its elements (line 5, with `Nrho` and `Nr`
/// the lengths of the tables).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetflSpacing {
    /// Spacing of the embedding tables in host density.
    pub drho: f64,
    /// Spacing of the radial tables.
    pub dr: f64,
    /// Interaction cutoff.
    pub cutoff: f64,
}

/// The text of an `eam/alloy` file with any number of elements: the three comment lines,
/// `Nelements names`, `Nrho drho Nr dr cutoff`, then per element its header line, `F` and
/// `f`, then `r phi` for every pair `(i, j)` with `i >= j` in LAMMPS's order, each table
/// five values to a line in shortest round-trip form. `r_phi(i, j)` gives a pair's table.
/// The one writer of setfl files: single-element files ([`Setfl::to_text`]) and the LAMMPS
/// export's alloys both use it.
pub fn setfl_text<'a>(
    comments: &[String; 3],
    elements: &[SetflElement],
    grid: &SetflSpacing,
    r_phi: impl Fn(usize, usize) -> &'a [f64],
) -> Result<String> {
    let first =
        elements.first().ok_or_else(|| CoreError::invalid("setfl elements", "at least one element, got none"))?;
    let (nrho, nr) = (first.embedding.len(), first.density.len());
    for (a, e) in elements.iter().enumerate() {
        if e.embedding.len() != nrho || e.density.len() != nr {
            return Err(CoreError::invalid(
                format!("setfl element {a}"),
                format!(
                    "tables of Nrho = {nrho} and Nr = {nr} points like the first element's, got {} and {}",
                    e.embedding.len(),
                    e.density.len()
                ),
            ));
        }
        if e.name.split_whitespace().count() != 1 {
            return Err(CoreError::invalid("setfl element", format!("a one-word name, got {:?}", e.name)));
        }
        for (what, table) in [("F(rho)", &e.embedding), ("f(r)", &e.density)] {
            if let Some((k, v)) = table.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(CoreError::invalid(
                    format!("setfl {what}[{k}] of element {a}"),
                    format!("a finite value, got {v}"),
                ));
            }
        }
    }
    let mut out = String::new();
    for c in comments {
        let line: String = c.chars().map(|ch| if ch == '\n' || ch == '\r' { ' ' } else { ch }).collect();
        out.push_str(&line);
        out.push('\n');
    }
    let names: Vec<&str> = elements.iter().map(|e| e.name.as_str()).collect();
    let _ = writeln!(out, "{} {}", elements.len(), names.join(" "));
    let _ = writeln!(out, "{nrho} {:e} {nr} {:e} {:e}", grid.drho, grid.dr, grid.cutoff);
    let push_table = |out: &mut String, table: &[f64]| {
        for row in table.chunks(5) {
            let line: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
            out.push_str(&line.join(" "));
            out.push('\n');
        }
    };
    for e in elements {
        let _ = writeln!(out, "{} {:e} {:e} {}", e.atomic_number, e.mass, e.lattice_constant, e.lattice_type);
        push_table(&mut out, &e.embedding);
        push_table(&mut out, &e.density);
    }
    for i in 0..elements.len() {
        for j in 0..=i {
            let table = r_phi(i, j);
            if table.len() != nr {
                return Err(CoreError::invalid(
                    format!("setfl r*phi ({i}, {j})"),
                    format!("Nr = {nr} values, got {}", table.len()),
                ));
            }
            push_table(&mut out, table);
        }
    }
    Ok(out)
}

impl Setfl {
    /// `Nrho`.
    pub fn nrho(&self) -> usize {
        self.embedding.len()
    }

    /// `Nr`.
    pub fn nr(&self) -> usize {
        self.density.len()
    }

    /// The largest tabulated host density, `(Nrho - 1) drho` (LAMMPS's `rhomax`).
    pub fn rho_max(&self) -> f64 {
        (self.nrho() as f64 - 1.0) * self.drho
    }

    /// Checks sizes and values: at least [`MIN_POINTS`] per table, equal radial tables,
    /// finite positive spacings, cutoff and mass, finite table values.
    pub fn validate(&self) -> Result<()> {
        let positive = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(CoreError::invalid(format!("setfl {name}"), format!("a finite value > 0, got {v}")))
            }
        };
        positive("drho", self.drho)?;
        positive("dr", self.dr)?;
        positive("cutoff", self.cutoff)?;
        positive("mass", self.mass)?;
        if self.nrho() < MIN_POINTS || self.nr() < MIN_POINTS {
            return Err(CoreError::invalid(
                "setfl tables",
                format!("at least {MIN_POINTS} points each, got Nrho = {}, Nr = {}", self.nrho(), self.nr()),
            ));
        }
        if self.r_phi.len() != self.nr() {
            return Err(CoreError::invalid(
                "setfl r_phi",
                format!("Nr = {} values (as many as the density table), got {}", self.nr(), self.r_phi.len()),
            ));
        }
        for (name, table) in [("F(rho)", &self.embedding), ("f(r)", &self.density), ("r*phi(r)", &self.r_phi)] {
            if let Some((k, v)) = table.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(CoreError::invalid(format!("setfl {name}[{k}]"), format!("a finite value, got {v}")));
            }
        }
        if self.element.split_whitespace().count() != 1 {
            return Err(CoreError::invalid("setfl element", format!("one word, got {:?}", self.element)));
        }
        if self.lattice_type.split_whitespace().count() != 1 {
            return Err(CoreError::invalid("setfl lattice_type", format!("one word, got {:?}", self.lattice_type)));
        }
        Ok(())
    }

    /// The file's text: full-precision values (shortest round-trip form), five to a line.
    pub fn to_text(&self) -> Result<String> {
        self.validate()?;
        let element = SetflElement {
            name: self.element.clone(),
            atomic_number: self.atomic_number,
            mass: self.mass,
            lattice_constant: self.lattice_constant,
            lattice_type: self.lattice_type.clone(),
            embedding: self.embedding.clone(),
            density: self.density.clone(),
        };
        let grid = SetflSpacing { drho: self.drho, dr: self.dr, cutoff: self.cutoff };
        setfl_text(&self.comments, std::slice::from_ref(&element), &grid, |_, _| &self.r_phi)
    }

    /// Writes the file (atomically).
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        write_file_atomically(path, &self.to_text()?)
    }

    /// Reads a file.
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| CoreError::io(name.clone(), e))?;
        let text = std::str::from_utf8(&bytes).map_err(|e| {
            let before = &bytes[..e.valid_up_to()];
            let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
            let column = before.len() - before.iter().rposition(|&b| b == b'\n').map_or(0, |k| k + 1) + 1;
            CoreError::parse(
                &name,
                Some(line),
                format!("expected UTF-8 text, found an invalid byte at column {column}"),
            )
        })?;
        Self::parse(text, &name)
    }

    /// Parses a file's text; `name` appears in errors, each with its 1-based line.
    pub fn parse(text: &str, name: &str) -> Result<Self> {
        let err = |line: usize, msg: String| CoreError::parse(name, Some(line), msg);
        let lines: Vec<&str> = text.lines().collect();
        if lines.len() < 6 {
            return Err(err(
                lines.len().max(1),
                format!(
                    "a setfl file has 3 comment lines, the element line, the `Nrho drho Nr dr cutoff` line and the element's `Z mass a lattice` line before its tables; the file ends after {} lines",
                    lines.len()
                ),
            ));
        }
        let comments = [lines[0].to_string(), lines[1].to_string(), lines[2].to_string()];

        let tokens: Vec<&str> = lines[3].split_whitespace().collect();
        let count: usize = match tokens.first() {
            Some(t) => t
                .parse()
                .map_err(|_| err(4, format!("expected the number of elements (an integer) first, got {t:?}")))?,
            None => return Err(err(4, "expected `1 ELEMENT`, the line is empty".into())),
        };
        if count != 1 {
            return Err(err(4, format!("only single-element files are supported (`1 ELEMENT`), this one has {count}")));
        }
        if tokens.len() != 2 {
            return Err(err(4, format!("expected `1 ELEMENT` (one element name), got {} names", tokens.len() - 1)));
        }
        let element = tokens[1].to_string();

        let tokens: Vec<&str> = lines[4].split_whitespace().collect();
        if tokens.len() != 5 {
            return Err(err(5, format!("expected five values `Nrho drho Nr dr cutoff`, got {}", tokens.len())));
        }
        let int = |t: &str, what: &str| -> Result<usize> {
            let n: usize = t.parse().map_err(|_| {
                if !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit()) {
                    err(5, format!("{what} = {t} is too large: a count must fit in {} bits", usize::BITS))
                } else {
                    err(5, format!("{what} must be a whole number, got {t:?}"))
                }
            })?;
            if n < MIN_POINTS {
                return Err(err(5, format!("{what} must be at least {MIN_POINTS}, got {n}")));
            }
            Ok(n)
        };
        let positive = |line: usize, t: &str, what: &str| -> Result<f64> {
            let v: f64 = t.parse().map_err(|_| err(line, format!("{what} must be a number, got {t:?}")))?;
            if !(v.is_finite() && v > 0.0) {
                return Err(err(line, format!("{what} must be finite and > 0, got {v}")));
            }
            Ok(v)
        };
        // A table spacing: its reciprocal (the look-up's scale) and the table's extent must be
        // finite doubles too.
        let spacing = |t: &str, what: &str, points: usize, count: &str| -> Result<f64> {
            let d = positive(5, t, what)?;
            if d < f64::MIN_POSITIVE || !(1.0 / d).is_finite() {
                return Err(err(
                    5,
                    format!("{what} = {d:e} is too small: 1/{what} overflows (at least {:e})", f64::MIN_POSITIVE),
                ));
            }
            if !((points as f64 - 1.0) * d).is_finite() {
                return Err(err(
                    5,
                    format!("{what} = {d:e} is too large: the table's extent ({count} - 1) {what} overflows"),
                ));
            }
            Ok(d)
        };
        let nrho = int(tokens[0], "Nrho")?;
        let nr = int(tokens[2], "Nr")?;
        let drho = spacing(tokens[1], "drho", nrho, "Nrho")?;
        let dr = spacing(tokens[3], "dr", nr, "Nr")?;
        let cutoff = positive(5, tokens[4], "cutoff")?;

        let tokens: Vec<&str> = lines[5].split_whitespace().collect();
        if tokens.len() < 2 {
            return Err(err(
                6,
                format!("expected `Z mass lattice-constant lattice-type`, got {} values", tokens.len()),
            ));
        }
        let atomic_number: i64 = tokens[0]
            .parse()
            .map_err(|_| err(6, format!("the atomic number Z must be an integer, got {:?}", tokens[0])))?;
        let mass = positive(6, tokens[1], "the mass")?;
        let lattice_constant = match tokens.get(2) {
            Some(t) => {
                t.parse::<f64>().map_err(|_| err(6, format!("the lattice constant must be a number, got {t:?}")))?
            }
            None => 0.0,
        };
        let lattice_type = tokens.get(3).map(|s| s.to_string()).unwrap_or_else(|| "none".into());

        // The tables: one stream of numbers from line 7 on, each with its line.
        let blocks = [("F(rho)", nrho), ("density f(r)", nr), ("r*phi(r)", nr)];
        let total = nr.checked_mul(2).and_then(|twice| twice.checked_add(nrho)).ok_or_else(|| {
            err(
                5,
                format!("Nrho = {nrho} and Nr = {nr} announce more table values (Nrho + 2 Nr) than a count can hold"),
            )
        })?;
        // Each value takes at least two bytes (a digit and a separator): a count the rest of
        // the file cannot hold is refused before anything is allocated for it.
        let rest: usize = lines.iter().skip(6).map(|l| l.len() + 1).sum();
        let room = rest / 2 + 1;
        if total > room {
            return Err(err(
                5,
                format!(
                    "Nrho = {nrho} and Nr = {nr} announce {total} table values ({} as doubles), but the {rest} bytes after line 6 hold at most {room}",
                    human_bytes(total as f64 * 8.0)
                ),
            ));
        }
        let mut values = Vec::with_capacity(total);
        for (k, line) in lines.iter().enumerate().skip(6) {
            let number = k + 1;
            for t in line.split_whitespace() {
                if values.len() == total {
                    return Err(err(
                        number,
                        format!(
                            "unexpected value {t:?} after the last table: line 5 announces Nrho = {nrho} and Nr = {nr}, i.e. {total} values ({nrho} of F, {nr} of f(r), {nr} of r*phi), and all of them have been read"
                        ),
                    ));
                }
                let (block, index) = locate(&blocks, values.len());
                let v: f64 = t.parse().map_err(|_| {
                    err(number, format!("expected a number (value {} of {block}), got {t:?}", index + 1))
                })?;
                if !v.is_finite() {
                    return Err(err(number, format!("value {} of {block} is not finite ({t})", index + 1)));
                }
                values.push(v);
            }
        }
        if values.len() < total {
            let (block, index) = locate(&blocks, values.len());
            return Err(err(
                lines.len(),
                format!(
                    "the file ends after {} of the {total} table values that line 5 announces (Nrho = {nrho}, Nr = {nr}): {block} has only {index} of its {} values",
                    values.len(),
                    blocks.iter().find(|b| b.0 == block).map(|b| b.1).unwrap_or(0)
                ),
            ));
        }
        let r_phi = values.split_off(nrho + nr);
        let density = values.split_off(nrho);
        let setfl = Self {
            comments,
            element,
            atomic_number,
            mass,
            lattice_constant,
            lattice_type,
            drho,
            dr,
            cutoff,
            embedding: values,
            density,
            r_phi,
        };
        Ok(setfl)
    }

    /// LAMMPS's interpolant of `F(rho)`.
    pub fn embedding_spline(&self) -> Result<LammpsSpline> {
        LammpsSpline::new(&self.embedding, self.drho)
    }

    /// LAMMPS's interpolant of the density function `f(r)`.
    pub fn density_spline(&self) -> Result<LammpsSpline> {
        LammpsSpline::new(&self.density, self.dr)
    }

    /// LAMMPS's interpolant of `r phi(r)`.
    pub fn pair_spline(&self) -> Result<LammpsSpline> {
        LammpsSpline::new(&self.r_phi, self.dr)
    }
}

/// A byte count in the largest unit that keeps it at least 1 (`8.0 TB`).
fn human_bytes(bytes: f64) -> String {
    let units = ["bytes", "kB", "MB", "GB", "TB", "PB", "EB", "ZB", "YB"];
    let mut value = bytes;
    let mut unit = 0;
    while value >= 1000.0 && unit + 1 < units.len() {
        value /= 1000.0;
        unit += 1;
    }
    if unit == 0 { format!("{bytes} bytes") } else { format!("{value:.1} {}", units[unit]) }
}

/// Which table value number `index` of the stream belongs to, and its index there.
fn locate(blocks: &[(&'static str, usize)], mut index: usize) -> (&'static str, usize) {
    for &(name, len) in blocks {
        if index < len {
            return (name, index);
        }
        index -= len;
    }
    (blocks.last().map(|b| b.0).unwrap_or(""), index)
}

/// LAMMPS `eam`'s interpolant of a table `f[k] = f(k delta)`: per interval the seven
/// coefficients of `PairEAM::interpolate`, looked up as `PairEAM::compute` does
/// (`p = x/delta + 1`, `m = clamp(int p, 1, n-1)`, `p -= m`, `p = min(p, 1)`), so beyond the
/// table the last interval's cubic is evaluated at its end.
#[derive(Clone, Debug, PartialEq)]
pub struct LammpsSpline {
    /// `coeff[m]` for LAMMPS's 1-based `m` (index 0 unused).
    coeff: Vec<[f64; 7]>,
    n: usize,
    delta: f64,
    inv_delta: f64,
}

impl LammpsSpline {
    /// The interpolant of `values` (at least [`MIN_POINTS`] finite values) with spacing `delta`.
    pub fn new(values: &[f64], delta: f64) -> Result<Self> {
        let n = values.len();
        if n < MIN_POINTS {
            return Err(CoreError::invalid("table", format!("at least {MIN_POINTS} points, got {n}")));
        }
        if !(delta.is_finite() && delta > 0.0) {
            return Err(CoreError::invalid("table spacing", format!("a finite spacing > 0, got {delta}")));
        }
        // LAMMPS's arithmetic, in its 1-based indexing.
        let mut s = vec![[0.0f64; 7]; n + 1];
        for m in 1..=n {
            s[m][6] = values[m - 1];
        }
        s[1][5] = s[2][6] - s[1][6];
        s[2][5] = 0.5 * (s[3][6] - s[1][6]);
        s[n - 1][5] = 0.5 * (s[n][6] - s[n - 2][6]);
        s[n][5] = s[n][6] - s[n - 1][6];
        for m in 3..=n - 2 {
            s[m][5] = ((s[m - 2][6] - s[m + 2][6]) + 8.0 * (s[m + 1][6] - s[m - 1][6])) / 12.0;
        }
        for m in 1..n {
            s[m][4] = 3.0 * (s[m + 1][6] - s[m][6]) - 2.0 * s[m][5] - s[m + 1][5];
            s[m][3] = s[m][5] + s[m + 1][5] - 2.0 * (s[m + 1][6] - s[m][6]);
        }
        s[n][4] = 0.0;
        s[n][3] = 0.0;
        for c in s.iter_mut().skip(1) {
            c[2] = c[5] / delta;
            c[1] = 2.0 * c[4] / delta;
            c[0] = 3.0 * c[3] / delta;
        }
        Ok(Self { coeff: s, n, delta, inv_delta: 1.0 / delta })
    }

    /// Number of table points.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the table is empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The spacing.
    pub fn delta(&self) -> f64 {
        self.delta
    }

    /// The last tabulated abscissa, `(n - 1) delta`.
    pub fn x_max(&self) -> f64 {
        (self.n as f64 - 1.0) * self.delta
    }

    #[inline(always)]
    fn locate(&self, x: f64) -> (&[f64; 7], f64) {
        let mut p = x * self.inv_delta + 1.0;
        // `as usize` truncates toward zero like LAMMPS's static_cast<int> for p >= 0, and
        // saturates at 0 for negative or NaN p, which the clamp then raises to 1.
        let m = (p as usize).clamp(1, self.n - 1);
        p -= m as f64;
        p = p.min(1.0);
        (&self.coeff[m], p)
    }

    /// The interpolated value at `x`.
    #[inline(always)]
    pub fn value(&self, x: f64) -> f64 {
        let (c, p) = self.locate(x);
        ((c[3] * p + c[4]) * p + c[5]) * p + c[6]
    }

    /// The derivative of the interpolant at `x`.
    #[inline(always)]
    pub fn derivative(&self, x: f64) -> f64 {
        let (c, p) = self.locate(x);
        (c[0] * p + c[1]) * p + c[2]
    }

    /// Value and derivative with one look-up.
    #[inline(always)]
    pub fn value_and_derivative(&self, x: f64) -> (f64, f64) {
        let (c, p) = self.locate(x);
        (((c[3] * p + c[4]) * p + c[5]) * p + c[6], (c[0] * p + c[1]) * p + c[2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Setfl {
        let nrho = 7;
        let nr = 6;
        Setfl {
            comments: ["a".into(), "b".into(), "c".into()],
            element: "X".into(),
            atomic_number: 0,
            mass: 0.7,
            lattice_constant: 0.0,
            lattice_type: "none".into(),
            drho: 0.25,
            dr: 0.5,
            cutoff: 2.5,
            embedding: (0..nrho).map(|k| (k as f64 * 0.25 - 1.0).powi(2) / 3.0).collect(),
            density: (0..nr).map(|k| 1.0 / (1.0 + k as f64)).collect(),
            r_phi: (0..nr).map(|k| 0.1 * k as f64).collect(),
        }
    }

    #[test]
    fn round_trip_is_exact() -> Result<()> {
        let s = sample();
        let back = Setfl::parse(&s.to_text()?, "x")?;
        assert_eq!(s, back);
        Ok(())
    }

    #[test]
    fn spline_reproduces_cubics_inside() -> Result<()> {
        let f = |x: f64| 1.0 - 2.0 * x + 0.5 * x * x - 0.25 * x * x * x;
        let df = |x: f64| -2.0 + x - 0.75 * x * x;
        let delta = 0.1;
        let values: Vec<f64> = (0..30).map(|k| f(k as f64 * delta)).collect();
        let s = LammpsSpline::new(&values, delta)?;
        // Away from the two end intervals the node slopes are exact for cubics.
        for k in 0..100 {
            let x = 0.3 + k as f64 * 0.021;
            assert!((s.value(x) - f(x)).abs() < 1e-13, "x = {x}");
            assert!((s.derivative(x) - df(x)).abs() < 1e-12, "x = {x}");
        }
        Ok(())
    }
}
