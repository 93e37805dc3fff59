//! `pair_style table` for the Lucy pair potential: one table of points, from which both the
//! file LAMMPS reads and LAMMPS's own linear interpolation of it are made.

use super::{SAMPLES, TABLE_INNER, TABLE_POINTS};
use isomorph_core::kernel::{Lucy, WeightFunction};
use isomorph_md::PairPotential;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The points of the Lucy table for unit masses: `r_k` evenly spaced in `r^2` (RSQ, as
/// LAMMPS recomputes them on reading) from [`TABLE_INNER`] to `h`, with `w(r_k)` and
/// `-w'(r_k)`. A pair of atom types of masses `m_a`, `m_b` scales both by `m_a m_b`.
#[derive(Clone, Debug)]
pub struct LucyTable {
    h: f64,
    r: Vec<f64>,
    energy: Vec<f64>,
    force: Vec<f64>,
}

impl LucyTable {
    /// The table of `kernel`.
    pub fn new(kernel: &Lucy) -> Self {
        let h = kernel.h();
        let (lo2, hi2) = (TABLE_INNER * TABLE_INNER, h * h);
        let r: Vec<f64> =
            (0..TABLE_POINTS).map(|k| (lo2 + (hi2 - lo2) * k as f64 / (TABLE_POINTS - 1) as f64).sqrt()).collect();
        let energy = r.iter().map(|&r| kernel.value(r)).collect();
        let force = r.iter().map(|&r| -kernel.derivative(r)).collect();
        Self { h, r, energy, force }
    }

    /// The `lucy.table` file: one section `LUCY_a_b` per pair of atom types `a <= b`.
    pub fn file_text(&self, types: &[f64]) -> String {
        let h = self.h;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "# Lucy pair potential phi(r) = m_i m_j w(r), w = C_D (1+3x)(1-x)^3, x = r/h, h = {h}\n\
             # written by isomorph export-lammps. Style `table linear {TABLE_POINTS}`, RSQ spacing, the same N in file and\n\
             # command: LAMMPS then uses these points as written (no re-spline) and interpolates e and f/r\n\
             # linearly in r^2. Why this length: the error falls as 1/N^2 where f/r is smooth in r^2 (about\n\
             # 2e-9 of the largest force at this N), but f/r = 12 C_D/h^2 (1 - r/h)^2 goes as sqrt(r^2) near\n\
             # r = 0, where a table in r^2 is poor; Lucy particles pass through each other, and this N keeps\n\
             # the force error below 1e-6 of the largest force down to r of about 0.006 h (isomorph\n\
             # export-lammps --json states both). The table starts at r = {TABLE_INNER} because LAMMPS aborts\n\
             # on a pair inside the table's start."
        );
        for (a, &ma) in types.iter().enumerate() {
            for (b, &mb) in types.iter().enumerate().skip(a) {
                let mm = ma * mb;
                let _ = writeln!(out, "\nLUCY_{}_{}\nN {TABLE_POINTS} RSQ {TABLE_INNER:?} {h:?}\n", a + 1, b + 1);
                for k in 0..TABLE_POINTS {
                    let _ =
                        writeln!(out, "{} {:?} {:?} {:?}", k + 1, self.r[k], mm * self.energy[k], mm * self.force[k]);
                }
            }
        }
        out
    }

    /// The input script's pair lines for `types`.
    pub fn pair_lines(&self, types: &[f64]) -> String {
        let mut out = format!("pair_style table linear {TABLE_POINTS}\n");
        for a in 0..types.len() {
            for b in a..types.len() {
                let _ =
                    writeln!(out, "pair_coeff {} {} lucy.table LUCY_{}_{} {:?}", a + 1, b + 1, a + 1, b + 1, self.h);
            }
        }
        out
    }

    /// LAMMPS's interpolation of this table.
    pub fn as_lammps_reads_it(&self) -> LinearTable {
        let innersq = TABLE_INNER * TABLE_INNER;
        let delta = (self.h * self.h - innersq) / (TABLE_POINTS - 1) as f64;
        let rsq: Vec<f64> = (0..TABLE_POINTS).map(|k| innersq + k as f64 * delta).collect();
        // LAMMPS keeps the file's e and divides the file's f by its own sqrt(rsq).
        let f = self.force.iter().zip(&rsq).map(|(f, a)| f / a.sqrt()).collect();
        LinearTable { innersq, invdelta: 1.0 / delta, rsq, e: self.energy.clone(), f }
    }
}

/// LAMMPS's linear table (`PairTable::compute_table`, style LINEAR, file points used as
/// written), for unit masses.
#[derive(Clone, Debug)]
pub struct LinearTable {
    innersq: f64,
    invdelta: f64,
    rsq: Vec<f64>,
    e: Vec<f64>,
    f: Vec<f64>,
}

impl LinearTable {
    /// (energy, force / r) at squared distance `rsq`, as `PairTable::compute` interpolates them.
    pub fn eval_r2(&self, rsq: f64) -> (f64, f64) {
        let itable = (((rsq - self.innersq) * self.invdelta) as usize).min(self.rsq.len() - 2);
        let fraction = (rsq - self.rsq[itable]) * self.invdelta;
        let e = self.e[itable] + fraction * (self.e[itable + 1] - self.e[itable]);
        let f_over_r = self.f[itable] + fraction * (self.f[itable + 1] - self.f[itable]);
        (e, f_over_r)
    }
}

/// The Lucy pair potential as LAMMPS evaluates it from the exported table: a pair
/// potential the MD engine can run, so the export compares two runs of one engine.
#[derive(Clone, Debug)]
pub struct LammpsTablePair {
    table: LinearTable,
    h: f64,
}

impl LammpsTablePair {
    /// LAMMPS's reading of `table`.
    pub fn new(table: &LucyTable) -> Self {
        Self { table: table.as_lammps_reads_it(), h: table.h }
    }
}

impl PairPotential for LammpsTablePair {
    fn range(&self) -> f64 {
        self.h
    }
    fn energy_r2(&self, m_i: f64, m_j: f64, r2: f64) -> f64 {
        if r2 < self.h * self.h { (m_i * m_j) * self.table.eval_r2(r2).0 } else { 0.0 }
    }
    fn force_over_r_r2(&self, m_i: f64, m_j: f64, r2: f64) -> f64 {
        if r2 < self.h * self.h { (m_i * m_j) * self.table.eval_r2(r2).1 } else { 0.0 }
    }
    fn describe(&self) -> String {
        format!("Lucy pair potential from LAMMPS's linear table, h = {}", self.h)
    }
}

/// What a table in r^2 cannot resolve: pairs closer than `resolved_from` (Lucy particles
/// pass through each other), where the force error exceeds 1e-6 of the largest force.
#[derive(Clone, Debug, Serialize)]
pub struct CloseApproach {
    /// From this distance on, the table's force error is at most 1e-6 of the largest force.
    pub resolved_from: f64,
    /// The largest force error below it (over r >= the table's start), relative to the
    /// largest force.
    pub relative_force_error_below: f64,
}

/// The interpolation errors of the Lucy table, energy and force each relative to its largest
/// magnitude, for r in [r_min/2, h] (`r_min` the initial state's smallest pair distance);
/// that range; and what happens closer.
pub fn table_interpolation_errors(
    kernel: &Lucy,
    table: &LinearTable,
    r_min: f64,
) -> (BTreeMap<String, f64>, [f64; 2], CloseApproach) {
    let h = kernel.h();
    let lo = if r_min.is_finite() { (0.5 * r_min).max(TABLE_INNER) } else { TABLE_INNER };
    // Per interval: largest energy and force errors; then scales over the whole table.
    let mut intervals = Vec::with_capacity(TABLE_POINTS - 1);
    let (mut se, mut sf) = (0.0f64, 0.0f64);
    for k in 0..TABLE_POINTS - 1 {
        let (a0, a1) = (table.rsq[k], table.rsq[k + 1]);
        let (mut de, mut df) = (0.0f64, 0.0f64);
        for p in SAMPLES {
            let r = (a0 + p * (a1 - a0)).sqrt();
            if r >= h {
                continue;
            }
            let (e, f_over_r) = table.eval_r2(r * r);
            let (e0, f0) = (kernel.value(r), -kernel.derivative(r));
            de = de.max((e - e0).abs());
            df = df.max((f_over_r * r - f0).abs());
            se = se.max(e0.abs());
            sf = sf.max(f0.abs());
        }
        intervals.push((a0.sqrt(), a1.sqrt(), de, df));
    }
    let (se, sf) = (se.max(f64::MIN_POSITIVE), sf.max(f64::MIN_POSITIVE));
    let (mut de, mut df) = (0.0f64, 0.0f64);
    let mut resolved_from = TABLE_INNER;
    let mut below = 0.0f64;
    for &(r0, r1, e, f) in &intervals {
        if r1 >= lo {
            de = de.max(e);
            df = df.max(f);
        }
        if f > 1e-6 * sf {
            resolved_from = r1;
        }
        if r0 < lo {
            below = below.max(f);
        }
    }
    let errors = BTreeMap::from([("pair_energy".to_string(), de / se), ("pair_force".to_string(), df / sf)]);
    let close = CloseApproach { resolved_from, relative_force_error_below: below / sf };
    (errors, [lo, h], close)
}
