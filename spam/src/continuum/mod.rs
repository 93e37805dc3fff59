//! Non-barotropic SPAM: the energy equation with work and heat, Newtonian viscosity, heat
//! conduction, gravity and damping (THEORY.md 8.2-8.4).
//!
//! Per particle the engine evolves the specific energy `e_i` besides positions and
//! velocities. With `S = sigma/rho^2`, `sigma = -P I + tau`, `q = Q/rho^2` and
//! `g_ij = grad_i w_ij = w'(r_ij) (x_i - x_j)/r_ij`:
//!
//! ```text
//! dv_i/dt = sum_j m_j (S_i + S_j) . g_ij                          + g - v_i/tau_damp
//! de_i/dt = -(1/2) sum_j m_j (S_i + S_j) : [(v_i - v_j) (x) g_ij] - sum_j m_j (q_i + q_j) . g_ij
//! (grad v)_i = sum_j (m_j/rho_j) (v_j - v_i) (x) g_ij,   (grad T)_i = sum_j (m_j/rho_j)(T_j - T_i) g_ij
//! tau = eta (L + L^T - (2/D) I tr L) + eta_V I tr L,      Q = -kappa grad T
//! ```
//!
//! The brackets are symmetric in `i, j` and `g_ij` is antisymmetric, so
//! `sum_i m_i (v_i^2/2 + e_i)` is conserved pair by pair (and momentum too), whatever the
//! stress and flux; gravity adds `-sum m g.x` to the energy that is conserved.
//!
//! Two optional terms beyond Hoover's form, both off by default, both conserving
//! `sum_i m_i (v_i^2/2 + e_i)` pair by pair (`v_ij = v_i - v_j`, `e_ij = r_ij/|r_ij|`):
//!
//! ```text
//! one-pass viscosity (replaces the tau term):
//!   dv_i/dt += sum_j m_j K_ij v_ij,  de_i/dt -= (1/2) sum_j m_j v_ij.K_ij.v_ij,
//!   K_ij = (2/(rho_i rho_j)) (w'(r_ij)/r_ij) [a I + b e_ij e_ij]   (a, b: Viscosity::one_pass_weights)
//! Monaghan's artificial viscosity, for v_ij.r_ij < 0 (hs = h/2):
//!   mu_ij = hs v_ij.r_ij/(r_ij^2 + eps hs^2),  Pi_ij = (-alpha cbar_ij mu_ij + beta mu_ij^2)/rhobar_ij
//!   dv_i/dt -= sum_j m_j Pi_ij g_ij,  de_i/dt += (1/2) sum_j m_j Pi_ij v_ij.g_ij
//! ```
//!
//! Each term is switched on only by the physics given to the engine: the main pair loop is
//! generic over `const` flags (viscous operator, conduction, artificial viscosity) chosen
//! once per evaluation, and the velocity- and temperature-gradient passes run only when
//! their term needs them, so what is off costs no pair work. Gravity and damping are per-particle additions after the
//! pair loop, skipped when absent.

mod pair_terms;
mod physics;
mod shifting;
mod walls;

pub use physics::{ContinuumPhysics, PressureForce};
pub use walls::{
    ImageWalls, WallState, image_temperature, image_temperature_of, image_temperature_slope, image_temperature_slope_of,
};

pub use isomorph_core::model::{ArtificialViscosity, InitialEnergy, Viscosity, ViscousOperator};
pub use isomorph_core::pair_terms::Matrix;

use isomorph_core::addons::AddOns;
use isomorph_core::eos::ThermalEos;
use isomorph_core::geometry::Boundary;
use isomorph_core::integrator::{Dynamics, Evaluation, Rates, TermClock, TimeStepLimit};
use isomorph_core::kernel::WeightFunction;
use isomorph_core::model::{GRADIENT_WITH_WALLS, check_wall};
use isomorph_core::neighbour::{ListKind, NeighbourList};
use isomorph_core::neighbourhood::Neighbourhood;
use isomorph_core::pair_terms::PairSum;
use isomorph_core::pairs::{density_sum, ordered_sum};
use isomorph_core::state::ParticleState;
use isomorph_core::{CoreError, Result, Vector};

use pair_terms::{Cloud, Terms, Work};
use shifting::Shifter;
use walls::Ghosts;

/// The non-barotropic SPAM engine (module docs give the equations).
#[derive(Debug)]
pub struct ContinuumEngine<const D: usize, E: ThermalEos, K: WeightFunction> {
    eos: E,
    kernel: K,
    neighbourhood: Neighbourhood<D>,
    physics: ContinuumPhysics<D>,
    initial: InitialEnergy,
    prepared: bool,
    /// `e_i - e(rho_i)` of each particle, when heat is inert (see [`ContinuumEngine::heat_is_inert`]).
    inert_heat: Option<Vec<f64>>,
    work: Work<D>,
    walls: Option<ImageWalls<D>>,
    ghosts: Option<Box<Ghosts<D>>>,
    addons: AddOns<D, K>,
    shifter: Shifter<D>,
    clock: TermClock,
    virial: VirialState,
}

/// Where the per-particle virial of the last evaluation stands. It is an observable, so a
/// step does not sum it: [`observe`](Dynamics::observe) does, from the list, positions and
/// work arrays that evaluation used, unless the end of the step is about to change them (a
/// shift, or a rebuild that wraps the positions and reorders the rows), which sums it first.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum VirialState {
    /// No rates evaluated yet (a resumed run observes before its first step).
    #[default]
    NoEvaluation,
    /// Rates evaluated, their virial not summed.
    Pending,
    /// The virial of the last evaluation is in `work.virial`.
    Summed,
}

impl<const D: usize, E: ThermalEos, K: WeightFunction> ContinuumEngine<D, E, K> {
    /// An engine for `eos` with `kernel` in `neighbourhood`, with the terms of `physics`.
    /// Gravity along a periodic axis is refused (its potential energy would jump when a
    /// particle is wrapped).
    pub fn new(
        eos: E,
        kernel: K,
        neighbourhood: Neighbourhood<D>,
        physics: ContinuumPhysics<D>,
        initial: InitialEnergy,
    ) -> Result<Self> {
        eos.validate()?;
        physics.validate()?;
        if neighbourhood.list.cutoff() < kernel.h() {
            return Err(CoreError::invalid(
                "neighbour cutoff",
                format!("at least the kernel support {}, got {}", kernel.h(), neighbourhood.list.cutoff()),
            ));
        }
        if let Some(g) = physics.gravity {
            for axis in 0..D {
                if g[axis] != 0.0 && neighbourhood.bx.is_periodic(axis) {
                    return Err(CoreError::invalid(
                        format!("model.gravity[{axis}]"),
                        "0 along a periodic axis (gravity needs a wall or an open axis to act along, or its potential energy jumps when particles wrap)",
                    ));
                }
            }
        }
        initial.validate()?;
        Ok(Self {
            eos,
            kernel,
            neighbourhood,
            physics,
            initial,
            prepared: false,
            inert_heat: None,
            work: Work::default(),
            walls: None,
            ghosts: None,
            addons: AddOns::none(),
            shifter: Shifter::default(),
            clock: TermClock::default(),
            virial: VirialState::NoEvaluation,
        })
    }

    /// The engine with Hamiltonian add-ons (the core potential against pairing and
    /// interpenetration, the density-gradient surface energy; [`isomorph_core::addons`]),
    /// whose forces act on the real particles from reals and wall images alike. The
    /// density-gradient term needs each image's full neighbourhood, which the images (only
    /// those within reach of a wall) do not have, so it is refused with image walls.
    pub fn with_addons(mut self, addons: AddOns<D, K>) -> Result<Self> {
        self.neighbourhood.require_range(addons.range(), "the add-ons' range")?;
        if addons.gradient().is_some() && self.walls.is_some() {
            return Err(CoreError::invalid(
                "model.gradient",
                "no density-gradient add-on together with image walls (an image's gradient needs neighbours beyond the images kept); use the core add-on, or reflecting walls without images",
            ));
        }
        self.addons = addons;
        Ok(self)
    }

    /// The Hamiltonian add-ons.
    pub fn addons(&self) -> &AddOns<D, K> {
        &self.addons
    }

    /// Whether the heat a barotropic fluid carries is inert: the pressure ignores `e`, and
    /// no viscosity, conduction or artificial viscosity moves heat or makes it. Then each
    /// particle keeps its `e - e(rho)` (its temperature), `e = e(rho) + (that)` follows the
    /// density, and the pair loop skips the energy equation: the scene runs the barotropic
    /// engine's pair work (the same trajectories, the energy the same Hamiltonian plus a
    /// constant), at its speed.
    pub fn heat_is_inert(&self) -> bool {
        let p = &self.physics;
        p.viscosity.is_none()
            && p.conductivity.is_none()
            && p.artificial_viscosity.is_none()
            && self.eos.mechanical_energy(1.0).is_some()
    }

    /// With inert heat, `e_i = e(rho_i) + (e_i - e(rho_i))_0` at the current density, the
    /// offsets taken the first time (so the first evaluation leaves `e` as it is).
    fn sync_inert_heat(&mut self, state: &mut ParticleState<D>) {
        if !self.heat_is_inert() {
            return;
        }
        let eos = &self.eos;
        let mechanical = |rho: f64| eos.mechanical_energy(rho).unwrap_or(0.0);
        let offsets = self.inert_heat.get_or_insert_with(|| {
            state.specific_energy.iter().zip(&state.density).map(|(&e, &rho)| e - mechanical(rho)).collect()
        });
        for ((e, &rho), &offset) in state.specific_energy.iter_mut().zip(&state.density).zip(offsets.iter()) {
            *e = mechanical(rho) + offset;
        }
        // The temperatures of this evaluation were taken before e caught up with rho.
        for ((t, &rho), &e) in self.work.temperature.iter_mut().zip(&state.density).zip(&state.specific_energy) {
            *t = eos.temperature(rho, e);
        }
    }

    /// The engine with image-particle walls ([`ImageWalls::from_spec`] checks a model's
    /// walls). The walls' axis must have a reflecting wall in the box at each end that has
    /// images (`reflecting`, or `reflecting-lower` for a floor alone).
    pub fn with_image_walls(mut self, walls: ImageWalls<D>) -> Result<Self> {
        let axis = walls.axis;
        if self.addons.gradient().is_some() {
            return Err(CoreError::invalid("model.gradient", GRADIENT_WITH_WALLS));
        }
        if axis >= D {
            return Err(CoreError::invalid("model.walls.axis", format!("an axis below {D}, got {axis}")));
        }
        if walls.lower.is_none() && walls.upper.is_none() {
            return Err(CoreError::invalid("model.walls", "a `lower` or an `upper` wall (or both), got neither"));
        }
        let boundary = self.neighbourhood.bx.boundaries()[axis];
        let fits = (walls.lower.is_none() || boundary.has_lower_wall())
            && (walls.upper.is_none() || boundary.has_upper_wall());
        if !fits {
            return Err(CoreError::invalid(
                "model.walls.axis",
                format!(
                    "an axis whose box boundary has a reflecting wall at each end with images (`reflecting`, `reflecting-lower` for a lower wall alone, `reflecting-upper` for an upper one; image walls on a periodic or open end make no sense); axis {axis} is {}",
                    serde_json::to_string(&boundary).unwrap_or_default()
                ),
            ));
        }
        for (name, wall) in [("lower", walls.lower), ("upper", walls.upper)] {
            if let Some(w) = wall {
                check_wall(name, axis, w.velocity.as_slice(), w.temperature, w.slip)?;
            }
        }
        let mut bx = self.neighbourhood.bx.clone();
        bx.set_boundary(axis, Boundary::Open);
        let list = NeighbourList::new(self.neighbourhood.list.cutoff(), 0.0, ListKind::Full, None)?;
        let state = ParticleState::new(Vec::new(), Vec::new())?;
        self.ghosts = Some(Box::new(Ghosts { state, images: Vec::new(), bx, list }));
        self.walls = Some(walls);
        Ok(self)
    }

    /// The equation of state.
    pub fn eos(&self) -> &E {
        &self.eos
    }

    /// The kernel.
    pub fn kernel(&self) -> &K {
        &self.kernel
    }

    /// The physics switched on.
    pub fn physics(&self) -> &ContinuumPhysics<D> {
        &self.physics
    }

    /// The box and neighbour list.
    pub fn neighbourhood(&self) -> &Neighbourhood<D> {
        &self.neighbourhood
    }

    /// Per-particle temperatures of the last evaluation (real particles first, then any
    /// wall images).
    pub fn temperatures(&self) -> &[f64] {
        &self.work.temperature
    }

    /// A description for reports.
    pub fn describe(&self) -> String {
        let mut text = format!("SPAM continuum, {}, kernel support h = {}", self.eos.describe(), self.kernel.h());
        if let Some(v) = self.physics.viscosity {
            let operator = match v.operator {
                ViscousOperator::TwoPass => "two-pass",
                ViscousOperator::OnePass => "one-pass",
            };
            text.push_str(&format!(", viscosity eta = {}, eta_V = {} ({operator})", v.shear, v.bulk));
        }
        if let Some(k) = self.physics.conductivity {
            text.push_str(&format!(", conduction kappa = {k}"));
            if self.physics.conduction_operator == ViscousOperator::OnePass {
                text.push_str(" (one-pass)");
            }
        }
        if self.physics.pressure == PressureForce::Difference {
            text.push_str(", pressure force in the difference form");
        }
        if let Some(g) = self.physics.gravity {
            text.push_str(&format!(", gravity {:?}", g.as_slice()));
        }
        if let Some(t) = self.physics.damping_time {
            text.push_str(&format!(", damping time {t}"));
        }
        if let Some(d) = self.physics.shifting {
            text.push_str(&format!(", particle shifting D = {d}"));
        }
        if let Some(av) = self.physics.artificial_viscosity {
            text.push_str(&format!(
                ", artificial viscosity alpha = {}, beta = {}, epsilon = {} (hs = h/2)",
                av.alpha, av.beta, av.epsilon
            ));
        }
        if !self.addons.is_empty() {
            text.push_str(", ");
            text.push_str(&self.addons.describe());
        }
        text
    }

    /// `rho_i = sum_j m_j w(r_ij)`, self term included, written to `state.density`.
    pub fn compute_density(&mut self, state: &mut ParticleState<D>) -> Result<()> {
        self.neighbourhood.prepare(state)?;
        density_sum(&self.neighbourhood.list, &state.positions, &state.masses, &self.kernel, &mut state.density);
        Ok(())
    }

    /// Sets the initial specific energy (from the engine's [`InitialEnergy`]). Called by the first
    /// [`compute_rates`](Dynamics::compute_rates) if not called before; call it yourself on
    /// the real state before stepping with RK4 (whose first evaluation is on a copy).
    pub fn prepare(&mut self, state: &mut ParticleState<D>) -> Result<()> {
        if self.prepared {
            return Ok(());
        }
        self.compute_density(state)?;
        state.specific_energy.resize(state.len(), 0.0);
        match self.initial {
            InitialEnergy::SpecificEnergy(e) => state.specific_energy.fill(e),
            InitialEnergy::Temperature(t) => {
                for (e, &rho) in state.specific_energy.iter_mut().zip(&state.density) {
                    *e = self.eos.specific_energy_at(rho, t);
                }
            }
            InitialEnergy::AsGiven => {}
        }
        self.prepared = true;
        self.shifter.last_time = Some(state.time);
        Ok(())
    }

    /// Particle shifting after a step (THEORY.md 8.13): the gradients of concentration,
    /// velocity and temperature at the state's positions (over reals and wall images, whose
    /// velocities and temperatures follow the wall rules), then the shift `-D dt grad C` with
    /// `dt` the time since the last shift, and the Taylor step of `v` and `T`.
    fn shift(&mut self, state: &mut ParticleState<D>, diffusivity: f64) -> Result<()> {
        let now = state.time;
        let Some(last) = self.shifter.last_time.replace(now) else { return Ok(()) };
        let dt = now - last;
        if dt <= 0.0 {
            return Ok(());
        }
        // RK4 applies the walls only after its step: the images must mirror particles inside.
        self.neighbourhood.apply_walls(state)?;
        let n = state.len();
        let Self { eos, kernel, neighbourhood, walls, ghosts, shifter, .. } = self;
        match (walls.as_ref(), ghosts.as_deref_mut()) {
            (Some(walls), Some(ghosts)) => {
                ghosts.build(state, walls, kernel)?;
                ghosts.fill_images(eos, walls);
                shifter.gradients(eos, kernel, &ghosts.list, &ghosts.state, n);
                state.density[..n].copy_from_slice(&ghosts.state.density[..n]);
            }
            _ => {
                neighbourhood.prepare(state)?;
                density_sum(&neighbourhood.list, &state.positions, &state.masses, kernel, &mut state.density);
                shifter.gradients(eos, kernel, &neighbourhood.list, state, n);
            }
        }
        shifter.apply(eos, state, diffusivity, dt)?;
        if let Some(offsets) = self.inert_heat.as_mut() {
            // Inert heat keeps e - e(rho) per particle: the shifted temperature's.
            let eos = &self.eos;
            for ((offset, &e), &rho) in offsets.iter_mut().zip(&state.specific_energy).zip(&state.density) {
                *offset = e - eos.mechanical_energy(rho).unwrap_or(0.0);
            }
        }
        Ok(())
    }
}

impl<const D: usize, E: ThermalEos, K: WeightFunction> ContinuumEngine<D, E, K> {
    /// Sums the last evaluation's virial if it is pending: over the wall images' list and
    /// copy of the state when there are image walls (which the list upkeep leaves alone),
    /// else over the engine's list and `state`, which must hold the positions that
    /// evaluation read.
    fn settle_virial(&mut self, state: &ParticleState<D>) {
        if self.virial != VirialState::Pending {
            return;
        }
        let inert = self.heat_is_inert();
        let n = state.len();
        let Self { kernel, neighbourhood, work, walls, ghosts, physics, .. } = self;
        match (walls.as_ref(), ghosts.as_deref()) {
            (Some(_), Some(g)) => work.run_pair_virial(kernel, &g.list, Cloud::of(&g.state), physics, inert, n),
            _ => work.run_pair_virial(kernel, &neighbourhood.list, Cloud::of(state), physics, inert, n),
        }
        self.virial = VirialState::Summed;
    }
}

impl<const D: usize, E: ThermalEos, K: WeightFunction> Dynamics<D> for ContinuumEngine<D, E, K> {
    fn compute_rates(&mut self, state: &mut ParticleState<D>, rates: &mut Rates<D>) -> Result<()> {
        let start = std::time::Instant::now();
        if !self.prepared {
            self.prepare(state)?;
        } else if self.walls.is_some() {
            // The density is summed over reals and images below; only the list is kept up.
            self.neighbourhood.prepare(state)?;
        } else {
            self.compute_density(state)?;
        }
        let n = state.len();
        let physics = self.physics;
        // Only the two-pass operator needs the velocity-gradient pass.
        let two_pass = physics.viscosity.filter(|v| v.operator == ViscousOperator::TwoPass);
        // Only the two-pass conduction needs the temperature-gradient pass.
        let conductivity = physics.conductivity.filter(|_| physics.conduction_operator == ViscousOperator::TwoPass);
        let sound = physics.artificial_viscosity.is_some();
        let inert = self.heat_is_inert();
        let Self { eos, kernel, neighbourhood, work, walls, ghosts, addons, clock, .. } = self;
        let mut start = clock.lap(if walls.is_some() { "neighbour list" } else { "density" }, start);
        match (walls.as_ref(), ghosts.as_deref_mut()) {
            (Some(walls), Some(ghosts)) => {
                ghosts.build(state, walls, kernel)?;
                ghosts.fill_images(eos, walls);
                start = clock.lap("wall images and density", start);
                work.thermodynamics(eos, &ghosts.state, sound, physics.pressure)?;
                ghosts.conduction_temperatures(&mut work.temperature, walls);
                start = clock.lap("equation of state", start);
                let ext = &ghosts.state;
                // Every pass sums the reals' rows only: the images' are their sources' mirrored.
                if let (Some(visc), Some(kappa)) = (two_pass, conductivity) {
                    work.transport_gradients(kernel, &ghosts.list, ext, n);
                    ghosts.mirror_velocity_gradients(&mut work.velocity_gradient, walls);
                    ghosts.mirror_temperature_gradients(&mut work.temperature_gradient, &work.temperature, walls);
                    work.viscous_stress_from_gradient(ext, visc);
                    work.heat_flux_from_gradient(ext, kappa);
                    start = clock.lap("viscous stress and heat flux (both gradients)", start);
                } else if let Some(visc) = two_pass {
                    work.velocity_gradient(kernel, &ghosts.list, ext, n);
                    ghosts.mirror_velocity_gradients(&mut work.velocity_gradient, walls);
                    work.viscous_stress_from_gradient(ext, visc);
                    start = clock.lap("viscous stress (velocity gradient)", start);
                } else if let Some(kappa) = conductivity {
                    work.temperature_gradient(kernel, &ghosts.list, ext, n);
                    ghosts.mirror_temperature_gradients(&mut work.temperature_gradient, &work.temperature, walls);
                    work.heat_flux_from_gradient(ext, kappa);
                    start = clock.lap("heat flux (temperature gradient)", start);
                }
                if physics.pressure == PressureForce::Difference {
                    work.gradient_correction(kernel, &ghosts.list, ext, n);
                }
                work.terms.resize(ext.len(), Terms::zero());
                work.run_pair_terms(kernel, &ghosts.list, ext, &physics, inert, n);
                start = clock.lap("pair terms", start);
                if !addons.is_empty() {
                    addons.compute(&ghosts.list, &ext.positions, &ext.masses);
                    start = clock.lap("add-ons", start);
                }
                // The real particles' densities include their images.
                state.density[..n].copy_from_slice(&ext.density[..n]);
            }
            _ => {
                work.thermodynamics(eos, state, sound, physics.pressure)?;
                start = clock.lap("equation of state", start);
                let list = &neighbourhood.list;
                if let (Some(visc), Some(kappa)) = (two_pass, conductivity) {
                    work.transport_gradients(kernel, list, state, n);
                    work.viscous_stress_from_gradient(state, visc);
                    work.heat_flux_from_gradient(state, kappa);
                    start = clock.lap("viscous stress and heat flux (both gradients)", start);
                } else if let Some(visc) = two_pass {
                    work.velocity_gradient(kernel, list, state, n);
                    work.viscous_stress_from_gradient(state, visc);
                    start = clock.lap("viscous stress (velocity gradient)", start);
                } else if let Some(kappa) = conductivity {
                    work.temperature_gradient(kernel, list, state, n);
                    work.heat_flux_from_gradient(state, kappa);
                    start = clock.lap("heat flux (temperature gradient)", start);
                }
                if physics.pressure == PressureForce::Difference {
                    work.gradient_correction(kernel, list, state, n);
                }
                work.terms.resize(n, Terms::zero());
                work.run_pair_terms(kernel, list, state, &physics, inert, n);
                start = clock.lap("pair terms", start);
                if !addons.is_empty() {
                    addons.compute(list, &state.positions, &state.masses);
                    start = clock.lap("add-ons", start);
                }
            }
        }
        rates.accelerations.resize(n, Vector::<D>::zeros());
        rates.energy_rates.resize(n, 0.0);
        for ((a, r), t) in rates.accelerations.iter_mut().zip(rates.energy_rates.iter_mut()).zip(&work.terms) {
            *a = t.acceleration;
            *r = t.energy_rate;
        }
        if !self.addons.is_empty() {
            for ((a, f), m) in rates.accelerations.iter_mut().zip(self.addons.forces()).zip(&state.masses) {
                *a += *f / *m;
            }
        }
        if let Some(g) = self.physics.gravity {
            for a in rates.accelerations.iter_mut() {
                *a += g;
            }
        }
        if let Some(tau) = self.physics.damping_time {
            let rate = 1.0 / tau;
            for (a, v) in rates.accelerations.iter_mut().zip(&state.velocities) {
                *a -= *v * rate;
            }
        }
        self.sync_inert_heat(state);
        self.virial = VirialState::Pending;
        self.clock.lap("gravity, drag and totals", start);
        Ok(())
    }

    fn observe(&mut self, state: &mut ParticleState<D>) -> Result<Evaluation> {
        self.sync_inert_heat(state);
        let internal: Vec<f64> = state.specific_energy.iter().zip(&state.masses).map(|(e, m)| m * e).collect();
        let mut potential = ordered_sum(&internal);
        if let Some(g) = self.physics.gravity {
            let gravitational: Vec<f64> =
                state.positions.iter().zip(&state.masses).map(|(x, m)| -m * g.dot(x)).collect();
            potential += ordered_sum(&gravitational);
        }
        if self.virial == VirialState::NoEvaluation {
            // A resumed run observes before its first step evaluates any rates (they come
            // from the checkpoint): the pair terms' inputs are evaluated here, on a copy, so
            // that the state the step starts from stays as it was (prepared first, as the
            // first evaluation would prepare it).
            if !self.prepared {
                self.prepare(state)?;
            }
            let mut copy = state.clone();
            let mut rates = Rates::new(state.len(), true);
            self.compute_rates(&mut copy, &mut rates)?;
            self.settle_virial(&copy);
        } else {
            self.settle_virial(state);
        }
        let virial: Vec<f64> = self.work.virial.iter().zip(&state.masses).map(|(w, m)| w * m).collect();
        let mut evaluation = Evaluation { potential_energy: potential, virial: ordered_sum(&virial) };
        if !self.addons.is_empty() {
            // Over reals and images (the last evaluation's), counting the reals' share.
            let n = state.len();
            let (list, ext) = match self.ghosts.as_deref() {
                Some(g) if self.walls.is_some() => (&g.list, &g.state),
                _ => (&self.neighbourhood.list, &*state),
            };
            let (positions, masses) = (ext.positions.clone(), ext.masses.clone());
            evaluation.potential_energy += self.addons.energy_of_first(list, &positions, &masses, n);
            evaluation.virial += self.addons.virial();
        }
        Ok(evaluation)
    }

    fn evolves_specific_energy(&self) -> bool {
        true
    }

    fn conserves_energy(&self) -> bool {
        self.physics.damping_time.is_none()
    }

    /// The explicit stability limits for `state` (whose density is current): sound
    /// `0.25 h/c_max`, viscous `0.125 rho_min h^2/(eta + eta_V)` (0.035 for the one-pass
    /// operator), conductive
    /// `0.1 rho_min c_v h^2/kappa` (THEORY.md 10.3-10.6), each only when its term is on.
    fn time_step_limits(&self, state: &ParticleState<D>) -> Vec<TimeStepLimit> {
        let h = self.kernel.h();
        let rho_min = state.density.iter().copied().fold(f64::INFINITY, f64::min);
        let c2_max = state
            .density
            .iter()
            .zip(&state.specific_energy)
            .map(|(&rho, &e)| self.eos.sound_speed_squared(rho, e))
            .fold(0.0f64, f64::max);
        let mut limits = Vec::new();
        if c2_max > 0.0 {
            limits.push(TimeStepLimit { name: "sound", formula: "0.25 h/c_max", value: 0.25 * h / c2_max.sqrt() });
        }
        if let Some(v) = self.physics.viscosity
            && v.shear + v.bulk > 0.0
        {
            // The one-pass operator damps the shortest waves fastest, at about 2.16 nu (2D) and
            // 2.84 nu (3D) on the h = 3 lattice, and velocity Verlet and leapfrog as they run
            // velocity-dependent rates are stable on a decay mode only for rate * dt <= 1
            // (THEORY.md 10.1, 10.4): 0.035 keeps that product at 0.68 (2D) and 0.89 (3D).
            let (coefficient, formula) = match v.operator {
                ViscousOperator::TwoPass => (0.125, "0.125 rho_min h^2/(eta + eta_V)"),
                ViscousOperator::OnePass => (0.035, "0.035 rho_min h^2/(eta + eta_V) (one-pass)"),
            };
            limits.push(TimeStepLimit {
                name: "viscous",
                formula,
                value: coefficient * rho_min * h * h / (v.shear + v.bulk),
            });
        }
        if let Some(av) = self.physics.artificial_viscosity
            && c2_max > 0.0
        {
            // Monaghan (1992): 0.3 hs/(c + 1.2 (alpha c + beta max mu)), with max mu ~ the
            // largest approach speed, at most 2 v_max.
            let v_max = state.velocities.iter().map(|v| v.norm()).fold(0.0f64, f64::max);
            let c = c2_max.sqrt();
            limits.push(TimeStepLimit {
                name: "artificial-viscosity",
                formula: "0.3 (h/2)/(c_max + 1.2 (alpha c_max + 2 beta v_max))",
                value: 0.3 * ArtificialViscosity::smoothing_length(h)
                    / (c + 1.2 * (av.alpha * c + 2.0 * av.beta * v_max)),
            });
        }
        if let Some(d) = self.physics.shifting {
            // The shift diffuses the concentration at up to D max|G|^2 (THEORY.md 8.13), as
            // conduction diffuses temperature.
            limits.push(TimeStepLimit { name: "shifting", formula: "0.1 h^2/D", value: 0.1 * h * h / d });
        }
        if let Some(k) = self.physics.conductivity
            && k > 0.0
        {
            // One-pass: the shortest waves decay fastest, at about 2.2 kappa/(rho c_v) per
            // spacing^2 at h = 3 (2.8 in 3D), against 0.44-0.48 with two passes (THEORY.md 10.5).
            let (coefficient, formula) = match self.physics.conduction_operator {
                ViscousOperator::TwoPass => (0.1, "0.1 rho_min c_v h^2/kappa"),
                ViscousOperator::OnePass => (0.035, "0.035 rho_min c_v h^2/kappa (one-pass)"),
            };
            limits.push(TimeStepLimit {
                name: "conductive",
                formula,
                value: coefficient * rho_min * self.eos.heat_capacity() * h * h / k,
            });
        }
        limits
    }

    /// With inert heat and no drag the rates depend on the positions alone: plain velocity
    /// Verlet, as for the barotropic engine.
    fn rates_depend_on_velocity(&self) -> bool {
        !self.heat_is_inert() || self.physics.damping_time.is_some()
    }

    /// The box and list: the trait's provided methods apply the walls right after each
    /// drift (so forces, and wall images, are computed with every particle inside) and wrap
    /// and rebuild at the end of each step.
    fn neighbourhood(&self) -> Option<&Neighbourhood<D>> {
        Some(&self.neighbourhood)
    }

    fn neighbourhood_mut(&mut self) -> Option<&mut Neighbourhood<D>> {
        Some(&mut self.neighbourhood)
    }

    /// Particle shifting if it is on, then the walls, wrapping and list upkeep.
    fn end_of_step(&mut self, state: &mut ParticleState<D>) -> Result<()> {
        if let Some(diffusivity) = self.physics.shifting {
            // The shift moves the particles the evaluation's virial is of: it is summed first.
            self.settle_virial(state);
            self.shift(state, diffusivity)?;
        }
        if self.walls.is_some() || self.virial != VirialState::Pending {
            return self.neighbourhood.end_of_step(state);
        }
        // A rebuild wraps the positions and reorders the rows: the virial is summed first,
        // over the list and positions the evaluation read (only at a rebuild, about every
        // few tens of steps).
        self.neighbourhood.apply_walls(state)?;
        let inert = self.heat_is_inert();
        let n = state.len();
        let Self { kernel, neighbourhood, work, physics, virial, .. } = self;
        let ParticleState { positions, velocities, masses, density, .. } = state;
        let (list, bx) = (&mut neighbourhood.list, &neighbourhood.bx);
        list.maintain_with(positions, bx, |list, positions| {
            let cloud = Cloud { positions, velocities, masses, density };
            work.run_pair_virial(kernel, list, cloud, physics, inert, n);
            *virial = VirialState::Summed;
        })?;
        Ok(())
    }

    fn term_seconds(&self) -> Vec<(&'static str, f64)> {
        self.clock.seconds()
    }
}
