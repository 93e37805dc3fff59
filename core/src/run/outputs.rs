//! Trajectory outputs, and the observer that records frames of a run.

use super::{Flow, Observer, Simulation, StepInfo};
use crate::error::{CoreError, Result};
use crate::geometry::SimulationBox;
use crate::io::{AtomicFile, write_extxyz_frame, write_lammps_dump_frame};
use crate::state::ParticleState;
use crate::vector::Vector;
use std::path::Path;

/// Something that records frames of a run.
pub trait Output<const D: usize> {
    /// Records the current frame; `accelerations` are those of this state, when known.
    fn record(
        &mut self,
        state: &ParticleState<D>,
        bx: &SimulationBox<D>,
        accelerations: Option<&[Vector<D>]>,
    ) -> Result<()>;
    /// Completes the output (moves files into place).
    fn finish(self: Box<Self>) -> Result<()>;
}

/// A trajectory file in one of the supported formats.
#[derive(Debug)]
pub struct TrajectoryFile {
    file: AtomicFile,
    format: TrajectoryFormat,
}

/// Trajectory formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrajectoryFormat {
    /// Extended XYZ.
    Extxyz,
    /// LAMMPS text dump.
    LammpsDump,
}

impl TrajectoryFormat {
    /// From a scene's `output.formats` entry.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "extxyz" => Ok(Self::Extxyz),
            "lammps-dump" => Ok(Self::LammpsDump),
            other => Err(CoreError::invalid("output.formats", format!("extxyz or lammps-dump, got {other:?}"))),
        }
    }

    /// The usual file name.
    pub fn file_name(self) -> &'static str {
        match self {
            Self::Extxyz => "trajectory.xyz",
            Self::LammpsDump => "trajectory.lammpstrj",
        }
    }
}

impl TrajectoryFile {
    /// A trajectory at `dir/<usual name>`.
    pub fn create(dir: &Path, format: TrajectoryFormat) -> Result<Self> {
        Ok(Self { file: AtomicFile::create(dir.join(format.file_name()))?, format })
    }

    /// A trajectory at `dir/<usual name>` that starts with `earlier` (the frames a stopped
    /// run wrote before its checkpoint).
    pub fn create_continuing(dir: &Path, format: TrajectoryFormat, earlier: &[u8]) -> Result<Self> {
        let mut file = AtomicFile::create(dir.join(format.file_name()))?;
        file.write_bytes(earlier)?;
        Ok(Self { file, format })
    }
}

impl<const D: usize> Output<D> for TrajectoryFile {
    fn record(
        &mut self,
        state: &ParticleState<D>,
        bx: &SimulationBox<D>,
        accelerations: Option<&[Vector<D>]>,
    ) -> Result<()> {
        let file = &mut self.file;
        match self.format {
            TrajectoryFormat::Extxyz => write_extxyz_frame(state, bx, accelerations, |text| file.write_str(text)),
            TrajectoryFormat::LammpsDump => {
                write_lammps_dump_frame(state, bx, accelerations, |text| file.write_str(text))
            }
        }
    }

    fn finish(self: Box<Self>) -> Result<()> {
        self.file.commit()
    }
}

/// Records frames of the first simulation into its outputs: the starting frame (when
/// `record_first`), every `every` steps (counted on `state.step`; 0: none between) and the
/// last step of the loop. The outputs stay open across loops (stages); the caller finishes them.
pub struct FrameWriter<'a, const D: usize> {
    /// Where frames go.
    pub outputs: &'a mut [Box<dyn Output<D>>],
    /// Steps between frames.
    pub every: u64,
    /// Record the state the loop starts from.
    pub record_first: bool,
}

impl<const D: usize> std::fmt::Debug for FrameWriter<'_, D> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FrameWriter").field("outputs", &self.outputs.len()).field("every", &self.every).finish()
    }
}

impl<const D: usize> FrameWriter<'_, D> {
    fn record(&mut self, sim: &Simulation<D>) -> Result<()> {
        for out in self.outputs.iter_mut() {
            out.record(&sim.state, &sim.bx, sim.accelerations())?;
        }
        Ok(())
    }
}

impl<const D: usize> Observer<D> for FrameWriter<'_, D> {
    fn begin(&mut self, sims: &mut [Simulation<D>], _first: &[crate::observables::Thermo]) -> Result<()> {
        match sims.first() {
            Some(sim) if self.record_first => self.record(sim),
            _ => Ok(()),
        }
    }

    fn wants_sample(&self, step: u64) -> bool {
        self.every > 0 && step.is_multiple_of(self.every)
    }

    fn after_step(&mut self, sims: &mut [Simulation<D>], info: &StepInfo<'_>) -> Result<Flow> {
        if let Some(sim) = sims.first()
            && (info.last || self.wants_sample(sim.state.step))
        {
            self.record(sim)?;
        }
        Ok(Flow::Continue)
    }
}
