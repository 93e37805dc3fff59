//! What a scene may ask of this machine, checked when it loads, before anything is allocated:
//! the memory a run would need against the machine's (a scene may raise the limit with
//! `memory_limit_gib`), and a kernel whose normalisation a double can hold.

use super::Scene;
use crate::error::{CoreError, Result};
use crate::kernel::WeightFunction;
use crate::lattice::{Lattice, checked_site_count};
use crate::model::{Model, model_kernel};
use crate::neighbour::ListKind;

/// Bytes in a GiB.
const GIB: f64 = 1024.0 * 1024.0 * 1024.0;

/// Bytes of one thermodynamic sample: the record kept in memory and its text in summary.json.
const BYTES_PER_SAMPLE: f64 = 400.0;

/// This machine's memory (`MemTotal` of /proc/meminfo), where the system says.
pub fn machine_memory_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// `bytes` in binary units, for messages ("1.5 TiB").
pub fn format_bytes(bytes: f64) -> String {
    let units = ["bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB", "ZiB", "YiB"];
    let mut value = bytes;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < units.len() {
        value /= 1024.0;
        unit += 1;
    }
    if unit == 0 { format!("{value:.0} bytes") } else { format!("{value:.1} {}", units[unit]) }
}

/// An estimate of what a run needs, by part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MemoryEstimate {
    /// Particles.
    pub particles: f64,
    /// Bytes per particle: state, integrator, neighbour list and its build, engine work
    /// arrays, a checkpoint copy, one trajectory frame as text.
    pub bytes_per_particle: f64,
    /// Thermodynamic samples kept for the summary.
    pub samples: f64,
}

impl MemoryEstimate {
    /// The estimate for `particles` particles in `dimension` dimensions at `number_density`,
    /// with a neighbour list of radius `reach` (`None`: an unknown range, counted as 64
    /// neighbours), and `samples` thermodynamic samples.
    pub fn new(
        dimension: usize,
        particles: f64,
        number_density: f64,
        reach: Option<f64>,
        list: ListKind,
        samples: f64,
    ) -> Self {
        let d = dimension as f64;
        let ball = match dimension {
            1 => 2.0,
            2 => std::f64::consts::PI,
            _ => 4.0 / 3.0 * std::f64::consts::PI,
        };
        let neighbours = reach.map_or(64.0, |r| number_density * ball * r.powi(dimension as i32));
        let stored = if list == ListKind::Half { 0.5 * neighbours } else { neighbours };
        // An entry is a u32 index and a u8 shift, held twice while a list is built.
        let list_bytes = 2.0 * 5.0 * stored + 8.0 * d + 40.0;
        // Positions, velocities, masses, density, specific energy; once in the state, once
        // more for a checkpoint or RK4 stage, and rates, RK4's four, leapfrog's half step.
        let state_bytes = 8.0 * (2.0 * d + 3.0) * 2.0 + 8.0 * (d + 1.0) * 6.0 + 8.0 * 4.0 * d;
        // Engine work arrays (gradients and stresses of the continuum engine are D x D).
        let engine_bytes = 8.0 * (d * d * 3.0 + 4.0 * d + 8.0);
        // One frame as text: about 13 numbers of up to 24 characters.
        let frame_bytes = 13.0 * 25.0;
        Self { particles, bytes_per_particle: list_bytes + state_bytes + engine_bytes + frame_bytes, samples }
    }

    /// The particles' part, in bytes.
    pub fn particle_bytes(&self) -> f64 {
        self.particles * self.bytes_per_particle
    }

    /// The samples' part, in bytes.
    pub fn sample_bytes(&self) -> f64 {
        self.samples * BYTES_PER_SAMPLE
    }

    /// The whole estimate, in bytes.
    pub fn bytes(&self) -> f64 {
        self.particle_bytes() + self.sample_bytes()
    }
}

/// The kernel of `model` in `dimension` dimensions, with its normalisation and force factor
/// finite and its value at 0 a normal double: `h = 1e-300` makes `5/(pi h^2)` infinite and
/// `h = 1e300` makes it zero, which would run as nonsense (an infinite or zero density).
pub fn check_kernel(model: &Model, dimension: usize, field: &str) -> Result<()> {
    let Some(h) = model.h() else { return Ok(()) };
    let kernel = model_kernel(dimension, h)?;
    let w0 = kernel.value(0.0);
    let factor = kernel.derivative_over_r_r2(0.0);
    if w0.is_finite() && w0 >= f64::MIN_POSITIVE && factor.is_finite() {
        return Ok(());
    }
    Err(CoreError::invalid(
        field,
        format!(
            "a smoothing length whose kernel a double can hold: with h = {h:?} in {dimension}D, w(0) = {w0:e} and w'(r)/r at 0 = {factor:e} (use lengths in units where h is between about 1e-60 and 1e60)"
        ),
    ))
}

impl Scene {
    /// The memory the scene's run would need, where the scene says how many particles (a
    /// lattice); `None` for a file, whose reader grows its buffers as the data arrives.
    pub fn memory_estimate(&self) -> Option<MemoryEstimate> {
        let lattice = self.lattice.as_ref()?;
        let particles = match (&lattice.cells, lattice.count) {
            (Some(c), _) => checked_site_count(c)? as f64,
            (None, Some(n)) => {
                let cells = match self.dimension {
                    1 => Lattice::<1>::cells_for_count(lattice.kind, n).ok()?.to_vec(),
                    2 => Lattice::<2>::cells_for_count(lattice.kind, n).ok()?.to_vec(),
                    _ => Lattice::<3>::cells_for_count(lattice.kind, n).ok()?.to_vec(),
                };
                cells.iter().map(|&c| c as f64).product()
            }
            (None, None) => return None,
        };
        let reach = model_range(&self.model).map(|r| r + self.neighbour.skin);
        let samples = self.steps as f64 / self.output.thermo_every.max(1) as f64 + 2.0 * self.stages.len() as f64;
        Some(MemoryEstimate::new(
            self.dimension,
            particles,
            lattice.number_density,
            reach,
            self.neighbour.list,
            samples,
        ))
    }

    /// Refuses a scene whose estimated memory exceeds the limit (`memory_limit_gib`, or this
    /// machine's memory), naming the field that asks for it.
    pub(super) fn check_memory(&self) -> Result<()> {
        let Some(estimate) = self.memory_estimate() else { return Ok(()) };
        let (limit, source) = match self.memory_limit_gib {
            Some(gib) => (gib * GIB, format!("the scene's memory_limit_gib = {gib}")),
            None => match machine_memory_bytes() {
                Some(bytes) => (bytes, format!("this machine has {} (MemTotal in /proc/meminfo)", format_bytes(bytes))),
                None => return Ok(()),
            },
        };
        if estimate.bytes() <= limit {
            return Ok(());
        }
        let raise = "set `memory_limit_gib` in the scene to raise the limit";
        if estimate.particle_bytes() >= estimate.sample_bytes() {
            let field = match self.lattice.as_ref().and_then(|l| l.cells.as_ref()) {
                Some(_) => "lattice.cells",
                None => "lattice.count",
            };
            let most = (limit / estimate.bytes_per_particle).floor();
            Err(CoreError::invalid(
                field,
                format!(
                    "a lattice that fits in memory: {:e} particles need about {} (about {:.0} bytes each: state, integrator, neighbour list, one frame), and {source}, enough for about {most:e} particles; {raise}",
                    estimate.particles,
                    format_bytes(estimate.bytes()),
                    estimate.bytes_per_particle
                ),
            ))
        } else {
            Err(CoreError::invalid(
                "output.thermo_every",
                format!(
                    "fewer thermodynamic samples: {} steps sampled every {} steps keep {:e} samples, about {}, and {source}; sample less often or {raise}",
                    self.steps,
                    self.output.thermo_every,
                    estimate.samples,
                    format_bytes(estimate.bytes())
                ),
            ))
        }
    }
}

/// The interaction range of a model, where it has one without reading a file.
fn model_range(model: &Model) -> Option<f64> {
    match model {
        Model::Barotropic(m) => Some(m.range()),
        Model::Continuum(m) => Some(m.range()),
        other => other.h(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_read_in_binary_units() {
        assert_eq!(format_bytes(512.0), "512 bytes");
        assert_eq!(format_bytes(1.5 * GIB), "1.5 GiB");
        assert_eq!(format_bytes(1e15), "909.5 TiB");
    }

    #[test]
    fn an_estimate_is_about_a_kilobyte_a_particle_in_2d() {
        let e = MemoryEstimate::new(2, 1e6, 1.0, Some(3.3), ListKind::Full, 0.0);
        assert!((500.0..3000.0).contains(&e.bytes_per_particle), "{}", e.bytes_per_particle);
    }
}
