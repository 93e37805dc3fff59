//! File formats: extended XYZ (written at full precision for ASE, OVITO and our own reader,
//! read back with every count checked; [`extxyz`]) and LAMMPS text dumps; all written through
//! [`AtomicFile`] so that a failed run leaves no half-written file behind.

pub mod extxyz;

pub use extxyz::{
    ExtxyzFrame, ExtxyzReader, extxyz_frame, extxyz_frame_with_forces, parse_extxyz, parse_extxyz_frames, read_extxyz,
    read_extxyz_frame_at, read_extxyz_frames, type_label, write_extxyz_frame,
};

/// Particles per piece of a frame's text handed to a file: a frame is never held whole.
pub const FRAME_PIECE: usize = 4096;

use crate::error::{CoreError, Result};
use crate::geometry::SimulationBox;
use crate::state::ParticleState;
use crate::vector::Vector;
use std::fmt::Write as _;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A file written under a temporary name (`NAME.partial` beside it) and moved into place only
/// by [`commit`](Self::commit). Dropped without a commit, or when the commit fails at any
/// point (flush, sync, rename), it removes the temporary file: no `.partial` is ever left.
#[derive(Debug)]
pub struct AtomicFile {
    path: PathBuf,
    partial: PathBuf,
    writer: Option<BufWriter<std::fs::File>>,
    /// Set once the partial file is gone: renamed into place or removed.
    settled: bool,
}

impl AtomicFile {
    /// Opens `path.partial` for writing.
    pub fn create(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        let Some(file_name) = path.file_name() else {
            return Err(CoreError::io(
                path.display().to_string(),
                std::io::Error::other("expected the path of a file, found a path that names no file"),
            ));
        };
        let mut name = file_name.to_os_string();
        name.push(".partial");
        let partial = path.with_file_name(name);
        let file = std::fs::File::create(&partial).map_err(|e| CoreError::io(partial.display().to_string(), e))?;
        Ok(Self { path, partial, writer: Some(BufWriter::new(file)), settled: false })
    }

    /// Appends text.
    pub fn write_str(&mut self, text: &str) -> Result<()> {
        self.write_bytes(text.as_bytes())
    }

    /// Appends bytes.
    pub fn write_bytes(&mut self, bytes: &[u8]) -> Result<()> {
        let partial = &self.partial;
        match self.writer.as_mut() {
            Some(w) => w.write_all(bytes).map_err(|e| CoreError::io(partial.display().to_string(), e)),
            None => Err(CoreError::io(partial.display().to_string(), std::io::Error::other("write after commit"))),
        }
    }

    /// Flushes, syncs and renames the file into place. On failure the partial file is
    /// removed before the error is returned.
    pub fn commit(mut self) -> Result<()> {
        let result = self.flush_and_rename();
        if result.is_err() {
            self.writer = None;
            let _ = std::fs::remove_file(&self.partial);
        }
        self.settled = true;
        result
    }

    fn flush_and_rename(&mut self) -> Result<()> {
        let partial = self.partial.display().to_string();
        if let Some(w) = self.writer.take() {
            let file = w.into_inner().map_err(|e| CoreError::io(partial.clone(), e.into_error()))?;
            file.sync_all().map_err(|e| CoreError::io(partial.clone(), e))?;
        }
        std::fs::rename(&self.partial, &self.path).map_err(|e| CoreError::io(self.path.display().to_string(), e))
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        // Close the file first: some systems refuse to remove an open one.
        self.writer = None;
        if !self.settled {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

/// Writes a whole file atomically.
pub fn write_file_atomically(path: impl AsRef<Path>, text: &str) -> Result<()> {
    let mut f = AtomicFile::create(path)?;
    f.write_str(text)?;
    f.commit()
}

/// One extended-XYZ frame as a file of its own, written atomically a piece at a time.
pub fn write_extxyz_file<const D: usize>(
    path: impl AsRef<Path>,
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
) -> Result<()> {
    let mut f = AtomicFile::create(path)?;
    write_extxyz_frame(state, bx, None, |text| f.write_str(text))?;
    f.commit()
}

/// One LAMMPS text-dump frame (`id type x y z vx vy vz mass`), with `%.17g`-equivalent
/// precision.
pub fn lammps_dump_frame<const D: usize>(state: &ParticleState<D>, bx: &SimulationBox<D>) -> String {
    lammps_dump_frame_with_forces(state, bx, None)
}

/// A LAMMPS dump frame with `fx fy fz` columns when accelerations are given.
pub fn lammps_dump_frame_with_forces<const D: usize>(
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
    accelerations: Option<&[Vector<D>]>,
) -> String {
    let mut out = String::with_capacity(state.len() * 160 + 300);
    let written: Result<()> = write_lammps_dump_frame(state, bx, accelerations, |text| {
        out.push_str(text);
        Ok(())
    });
    // The sink above never fails.
    let _ = written;
    out
}

/// [`lammps_dump_frame_with_forces`]'s text handed to `sink` a piece at a time (the header,
/// then [`FRAME_PIECE`] particles per piece).
pub fn write_lammps_dump_frame<const D: usize>(
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
    accelerations: Option<&[Vector<D>]>,
    mut sink: impl FnMut(&str) -> Result<()>,
) -> Result<()> {
    let mut out = String::with_capacity(state.len().min(FRAME_PIECE) * 160 + 300);
    let _ = writeln!(out, "ITEM: TIMESTEP\n{}", state.step);
    let _ = writeln!(out, "ITEM: NUMBER OF ATOMS\n{}", state.len());
    let letters: Vec<&str> =
        (0..3).map(|a| if a < D { if bx.is_periodic(a) { "pp" } else { "ff" } } else { "pp" }).collect();
    let _ = writeln!(out, "ITEM: BOX BOUNDS {}", letters.join(" "));
    for a in 0..3 {
        let (lo, hi) = if a < D { (bx.lower()[a], bx.upper()[a]) } else { (-0.5, 0.5) };
        let _ = writeln!(out, "{lo:?} {hi:?}");
    }
    let _ = writeln!(
        out,
        "ITEM: ATOMS id type x y z vx vy vz mass{}",
        if accelerations.is_some() { " fx fy fz" } else { "" }
    );
    for i in 0..state.len() {
        let mut x = state.positions[i];
        bx.wrap(&mut x);
        let v = state.velocities[i];
        let _ = write!(out, "{} 1", i + 1);
        for a in 0..3 {
            let _ = write!(out, " {:?}", if a < D { x[a] } else { 0.0 });
        }
        for a in 0..3 {
            let _ = write!(out, " {:?}", if a < D { v[a] } else { 0.0 });
        }
        let _ = write!(out, " {:?}", state.masses[i]);
        if let Some(acc) = accelerations {
            for a in 0..3 {
                let _ = write!(out, " {:?}", if a < D { state.masses[i] * acc[i][a] } else { 0.0 });
            }
        }
        let _ = writeln!(out);
        if (i + 1) % FRAME_PIECE == 0 {
            sink(&out)?;
            out.clear();
        }
    }
    sink(&out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("isomorph-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("tmp dir");
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .expect("list")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn atomic_file_leaves_nothing_when_dropped() {
        let dir = scratch("drop");
        let path = dir.join("x.txt");
        {
            let mut f = AtomicFile::create(&path).expect("create");
            f.write_str("half").expect("write");
        }
        assert!(!path.exists());
        assert!(entries(&dir).is_empty());
        write_file_atomically(&path, "whole").expect("write");
        assert_eq!(std::fs::read_to_string(&path).expect("read"), "whole");
        assert_eq!(entries(&dir), ["x.txt"]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_failed_rename_leaves_no_partial_file() {
        // A directory where the file should go: the rename fails after the flush and sync.
        let dir = scratch("rename");
        let path = dir.join("summary.json");
        std::fs::create_dir(&path).expect("a directory in the way");
        std::fs::write(path.join("inside"), "keep").expect("a file in it");
        let mut f = AtomicFile::create(&path).expect("create");
        f.write_str("{}").expect("write");
        let e = f.commit().expect_err("a file cannot replace a non-empty directory");
        assert!(e.to_string().contains("summary.json"), "{e}");
        assert_eq!(entries(&dir), ["summary.json"], "the partial file is gone");
        assert_eq!(std::fs::read_to_string(path.join("inside")).expect("untouched"), "keep");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_commit_into_a_removed_directory_fails_and_leaves_nothing() {
        let dir = scratch("removed");
        let out = dir.join("out");
        std::fs::create_dir(&out).expect("out");
        let mut f = AtomicFile::create(out.join("final.xyz")).expect("create");
        f.write_str("1\n").expect("write");
        std::fs::remove_dir_all(&out).expect("remove the folder under the open file");
        assert!(f.commit().is_err());
        assert!(entries(&dir).is_empty(), "{:?}", entries(&dir));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_path_without_a_file_name_is_an_error() {
        let e = AtomicFile::create("..").expect_err("no file name");
        assert!(e.to_string().contains("names no file"), "{e}");
    }
}
