//! The initial state and box a scene describes: a lattice (with seeded jitter and thermal
//! velocities) or the first frame of an extended-XYZ file.

use super::{Scene, VelocitySource};
use crate::error::{CoreError, Result};
use crate::geometry::{Boundary, SimulationBox};
use crate::io::read_extxyz;
use crate::lattice::{Lattice, thermal_velocities};
use crate::state::ParticleState;
use crate::vector::{Vector, from_slice};

impl Scene {
    /// The initial state and box the scene describes, validated (every particle inside
    /// walled axes, finite values, positive masses).
    pub fn initial_state<const D: usize>(&self) -> Result<(ParticleState<D>, SimulationBox<D>)> {
        if D != self.dimension {
            return Err(CoreError::invalid(
                "dimension",
                format!("{D} for this call, the scene says {}", self.dimension),
            ));
        }
        let boundaries = |default: [Boundary; D]| -> [Boundary; D] {
            match &self.boundaries {
                Some(b) => std::array::from_fn(|a| b[a]),
                None => default,
            }
        };
        let (mut state, bx) = if let Some(spec) = &self.lattice {
            let cells: [usize; D] = match (&spec.cells, spec.count) {
                (Some(c), _) => std::array::from_fn(|a| c[a]),
                (None, Some(n)) => Lattice::<D>::cells_for_count(spec.kind, n)?,
                (None, None) => return Err(CoreError::invalid("lattice.count", "`cells` or `count`")),
            };
            let explicit_box = self.explicit_box::<D>(boundaries([Boundary::Periodic; D]))?;
            let origin = match (&spec.origin, &explicit_box) {
                (Some(o), _) => {
                    if o.len() != D {
                        return Err(CoreError::invalid("lattice.origin", format!("{D} entries, got {}", o.len())));
                    }
                    from_slice::<D>(o)
                }
                (None, Some(b)) => *b.lower(),
                (None, None) => Vector::<D>::zeros(),
            };
            let lattice = Lattice::new(spec.kind, cells, spec.number_density, origin)?;
            let bx = match explicit_box {
                Some(b) => b,
                None => SimulationBox::new(origin, lattice.extent(), boundaries([Boundary::Periodic; D]))?,
            };
            let n = lattice.len();
            let mut positions = lattice.positions();
            if !(spec.jitter.is_finite() && (0.0..0.5).contains(&spec.jitter)) {
                return Err(CoreError::invalid(
                    "lattice.jitter",
                    format!("a fraction of the spacing in [0, 0.5), got {}", spec.jitter),
                ));
            }
            if spec.jitter > 0.0 {
                // A stream of its own (seed + 1), so the velocities do not change with it.
                let mut rng = crate::rng::Rng::new(self.seed.wrapping_add(1));
                let amplitude = spec.jitter * lattice.spacing();
                for x in &mut positions {
                    for a in 0..D {
                        x[a] += amplitude * (2.0 * rng.uniform() - 1.0);
                    }
                    bx.wrap(x);
                }
            }
            (ParticleState::new(positions, self.masses_for(n))?, bx)
        } else {
            let file = self.initial_state.as_deref().unwrap_or_default();
            let path = self.base_dir.join(file);
            let frame = read_extxyz::<D>(&path)?;
            let mut state = frame.state.clone();
            if !frame.has_masses {
                state.masses = self.masses_for(state.len());
            }
            let bx = match self.explicit_box::<D>(boundaries([Boundary::Periodic; D]))? {
                Some(b) => b,
                None => match frame.simulation_box()? {
                    Some(b) => {
                        let kinds = boundaries(*b.boundaries());
                        SimulationBox::new(*b.lower(), *b.lengths(), kinds)?
                    }
                    None => {
                        return Err(CoreError::invalid(
                            "box",
                            format!("a `box` in the scene, since {} has no Lattice in its header", path.display()),
                        ));
                    }
                },
            };
            if frame.has_velocities && self.temperature.is_some() && self.velocities.is_none() {
                return Err(CoreError::invalid(
                    "velocities",
                    format!(
                        "\"from-file\" or \"thermal\": {} has velocities and the scene a `temperature`; say whether to keep the file's (`\"velocities\": \"from-file\"`, without `temperature`) or to draw new ones at the temperature (`\"velocities\": \"thermal\"`)",
                        path.display()
                    ),
                ));
            }
            state.time = 0.0;
            state.step = 0;
            (state, bx)
        };
        if let Some(t) = self.temperature
            && self.velocities != Some(VelocitySource::FromFile)
        {
            state.velocities = thermal_velocities::<D>(&state.masses, t, self.seed)?;
        }
        state.validate(&bx)?;
        self.check_speeds(&state)?;
        Ok((state, bx))
    }

    /// The notice a run prints when the scene replaces an `initial_state` file's velocities.
    pub fn velocity_notice(&self) -> Option<String> {
        let file = self.initial_state.as_deref()?;
        let t = self.temperature?;
        (self.velocities == Some(VelocitySource::Thermal)).then(|| {
            format!(
                "velocities of {file} replaced by thermal ones at temperature {t} (seed {}), as `\"velocities\": \"thermal\"` asks",
                self.seed
            )
        })
    }

    /// Refuses initial speeds that carry a particle across the whole interaction range in one
    /// step: the run would be meaningless from the first step, and the cause is an input.
    fn check_speeds<const D: usize>(&self, state: &ParticleState<D>) -> Result<()> {
        let Some(range) = self.model.h() else { return Ok(()) };
        let Some((i, speed)) = state.velocities.iter().map(|v| v.norm()).enumerate().max_by(|a, b| a.1.total_cmp(&b.1))
        else {
            return Ok(());
        };
        let step = speed * self.dt;
        if step <= range {
            return Ok(());
        }
        let (velocity_field, source) = match (self.temperature, self.velocities) {
            (Some(t), v) if v != Some(VelocitySource::FromFile) => {
                ("temperature", format!("drawn at temperature {t:?}"))
            }
            _ => ("initial_state", format!("of {}", self.initial_state.as_deref().unwrap_or("the initial state"))),
        };
        // Which input is wrong: a particle that crosses the range in under a thousandth of a
        // time unit is absurdly fast in any units a scene uses; otherwise dt is too long.
        let field = if speed > 1e3 * range { velocity_field } else { "dt" };
        Err(CoreError::invalid(
            field,
            format!(
                "a time step and initial speeds that move a particle less than the interaction range h = {range:?} per step; the velocities {source} reach {speed:.4e} (particle {i}), which moves it {step:.4e} per step of dt = {:?}: lower dt, or the speeds",
                self.dt
            ),
        ))
    }

    /// The masses of `n` particles: `species_masses` in turn, or `mass` for all.
    pub fn masses_for(&self, n: usize) -> Vec<f64> {
        match &self.species_masses {
            Some(list) if !list.is_empty() => (0..n).map(|i| list[i % list.len()]).collect(),
            _ => vec![self.mass; n],
        }
    }

    fn explicit_box<const D: usize>(&self, kinds: [Boundary; D]) -> Result<Option<SimulationBox<D>>> {
        let Some(b) = &self.box_spec else { return Ok(None) };
        let lower = b.lower.as_deref().map(from_slice::<D>).unwrap_or_else(Vector::<D>::zeros);
        SimulationBox::new(lower, from_slice::<D>(&b.lengths), kinds).map(Some)
    }
}
