//! `{"kind": "continuum", ...}`: non-barotropic SPAM, the model of the continuum engine.
//!
//! ```json
//! {"kind": "continuum", "h": 3,
//!  "eos": {"kind": "ideal-gas", "gamma": 2},
//!  "viscosity": {"shear": 0.1, "bulk": 0, "operator": "two-pass"},
//!  "conduction": {"kappa": 0.1},
//!  "gravity": [0, -0.01],
//!  "damping": null,
//!  "initial_temperature": 1.0}
//! ```
//!
//! - `eos`: `{"kind": "ideal-gas", "gamma": g}` (`P = (g-1) rho e`, `T = (g-1) e`), or
//!   `{"kind": "barotropic", "eos": {<a barotropic model.eos>}, "c_v": 1}` (`P = P(rho)`,
//!   `e = e(rho) + c_v T`: a barotropic fluid that carries heat).
//! - `viscosity`, `conduction`, `gravity`, `damping` (`{"time": tau}`), `artificial_viscosity`:
//!   each term is on only when present (and not `null`). Gravity must be zero along periodic
//!   axes (checked against the box when the engine is built).
//! - `viscosity.operator`: `"two-pass"` (default; Hoover's symmetric form, velocity gradient
//!   then stress) or `"one-pass"` (one pair sum along `v_ij`, Morris et al. 1997 /
//!   Espanol-Revenga 2003, which damps the lattice-scale row modes the two-pass form cannot;
//!   bulk viscosity at most `(1 + 2/D)` times the shear).
//! - `pressure`: `{"form": "difference"}` replaces Hoover's symmetric pressure force by the
//!   difference form `-(1/rho_i) sum_j (m_j/rho_j)(P_j - P_i) grad_i w_ij` (THEORY.md 8.12), which
//!   is exactly zero for a uniform pressure on any arrangement, so a particle arrangement under
//!   pressure has no shear stiffness; linear momentum and energy are then conserved only to
//!   the consistency error of the arrangement. Absent (or `"symmetric"`): Hoover's form.
//! - `shifting`: `{"diffusivity": D}`: after each step every particle moves down the gradient
//!   of the particle concentration by `-D dt grad C`, its velocity and temperature re-read at
//!   the new point (THEORY.md 8.13); zero on a lattice, it keeps an arrangement even without
//!   a force (with the difference form, which has none).
//! - `conduction.operator`: `"two-pass"` (default: the SPH temperature gradient, then the
//!   divergence of the flux) or `"one-pass"` (Brookshaw 1985, Cleary and Monaghan 1999: one
//!   pair sum in `T_i - T_j`, which damps every lattice mode of the temperature).
//! - `artificial_viscosity`: `{"alpha": 1, "beta": 2, "epsilon": 0.01}` (`epsilon` optional),
//!   Monaghan's pair pressure between approaching particles, with `hs = h/2` in `mu_ij`.
//! - `walls`: `{"axis": 1, "lower": {"velocity": [0, 0], "temperature": 1}, "upper": {...}}`,
//!   image-particle walls at the ends of a walled axis (THEORY.md 9.2-9.4): particles within `h`
//!   of a wall are mirrored across it with velocity `2 v_wall - v` and temperature
//!   `2 T_wall - T` (no `temperature`: an adiabatic wall, images keep `T`; with
//!   `"image_temperature": "positive"`, a positive tail beyond `T = 3 T_wall/2`; `"geometric"`,
//!   `T_wall^2/T`; `"split"`, the positive rule's pressure but conduction with `2 T_wall - T`). `"slip": true`
//!   makes a free-slip wall (images get the mirrored velocity). An end left out has no
//!   images (a floor alone: `"lower"` only, on a `reflecting-lower` axis).
//! - `initial_temperature` or `initial_specific_energy` (at most one): how `e` starts; with
//!   neither, `e` comes from the `initial_state` file's `specific_energy` column (a lattice
//!   scene must give one).

use super::{CoreSpec, GradientSpec, ModelSpec, ThermalEosSpec, model_kernel, validate_addons};
use crate::{CoreError, Result};
use serde::{Deserialize, Serialize};

/// How the Newtonian viscous force is discretised (`model.viscosity.operator`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ViscousOperator {
    /// Hoover's symmetric form: the velocity gradient by the SPH gradient, then the stress
    /// `tau` inside the symmetric motion equation. Exact for the isomorphisms, conserves
    /// angular momentum; but the SPH gradient of the row mode `v = (-1)^row` is exactly zero
    /// on a lattice, so that mode (and, slowly, its neighbours) is never damped.
    #[default]
    TwoPass,
    /// One pair sum for the second derivative (Morris et al. 1997 for shear; Espanol and
    /// Revenga 2003 for the general form): along `v_ij` and `r_ij` with the weight
    /// `w'(r)/r`, with the pair's lost kinetic energy shared as heat. Its symbol grows
    /// monotonically to the shortest wavelength, so the lattice-scale modes are damped
    /// fastest. Linear and angular momentum: linear only.
    OnePass,
}

impl ViscousOperator {
    /// The scene spelling.
    pub fn name(self) -> &'static str {
        match self {
            ViscousOperator::TwoPass => "two-pass",
            ViscousOperator::OnePass => "one-pass",
        }
    }
}

/// How the pressure force is discretised (`model.pressure.form`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PressureForm {
    /// Hoover's symmetric form `-sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2) grad_i w_ij`, with the
    /// work `(1/2) sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2) v_ij . grad_i w_ij`: momentum and energy
    /// exactly conserved pair by pair; the isomorphisms need it. A uniform pressure acting on
    /// a non-uniform arrangement pushes particles toward lower density, which makes any
    /// arrangement under pressure an elastic solid (a shear modulus proportional to `P`).
    #[default]
    Symmetric,
    /// The difference form `-sum_j m_j (P_j - P_i)/(rho_i rho_j) grad_i w_ij`, with the work
    /// `(P_i/rho_i^2) sum_j m_j v_ij . grad_i w_ij` (exactly `(P_i/rho_i^2) d rho_i/dt`, so each
    /// particle's entropy is kept without dissipation). Exactly zero for a uniform pressure on
    /// any arrangement: no lattice shear stiffness. The pair forces are not antisymmetric, so
    /// linear momentum and energy are conserved only as far as `sum_j (m_j/rho_j) grad_i w_ij`
    /// vanishes (THEORY.md 8.12).
    Difference,
}

impl PressureForm {
    /// The scene spelling.
    pub fn name(self) -> &'static str {
        match self {
            PressureForm::Symmetric => "symmetric",
            PressureForm::Difference => "difference",
        }
    }

    /// Whether this is the difference form.
    pub fn is_difference(self) -> bool {
        self == PressureForm::Difference
    }
}

/// The pressure force's discretisation (`model.pressure`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressureSpec {
    /// `symmetric` (Hoover's) or `difference`.
    pub form: PressureForm,
}

/// Particle shifting (`model.shifting`): after each step every particle moves by
/// `-D dt grad C` (`C` the particle concentration) and its velocity and temperature are
/// re-read there (THEORY.md 8.13).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shifting {
    /// The shifting diffusivity `D > 0` (length^2/time).
    pub diffusivity: f64,
}

impl Shifting {
    /// `Ok` for a finite diffusivity `> 0`.
    pub fn validate_diffusivity(diffusivity: f64) -> Result<()> {
        if diffusivity.is_finite() && diffusivity > 0.0 {
            Ok(())
        } else {
            Err(CoreError::invalid(
                "model.shifting.diffusivity",
                format!("a finite shifting diffusivity > 0, got {diffusivity}"),
            ))
        }
    }
}

/// Newtonian viscosity (`model.viscosity`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Viscosity {
    /// Shear viscosity `eta >= 0`.
    pub shear: f64,
    /// Bulk viscosity `eta_V >= 0` (default 0).
    #[serde(default)]
    pub bulk: f64,
    /// The discretisation (default two-pass).
    #[serde(default)]
    pub operator: ViscousOperator,
}

impl Viscosity {
    /// Two-pass (Hoover's symmetric form) viscosity.
    pub fn two_pass(shear: f64, bulk: f64) -> Self {
        Self { shear, bulk, operator: ViscousOperator::TwoPass }
    }

    /// The one-pass pair weights `(a, b)` in `D` dimensions: the pair sum
    /// `2 sum_j m_j/(rho_i rho_j) (w'/r) [a v_ij + b (e_ij . v_ij) e_ij]` tends to
    /// `(1/rho) [a' lap v + b'/(D+2) (lap v + 2 grad div v)]`, using the lattice moments
    /// `-sum V w'/r x_a x_b = delta_ab` and its fourth-moment isotropy; matching
    /// `div tau = eta lap v + (eta (1 - 2/D) + eta_V) grad div v` gives
    /// `b = (D+2)/2 (eta (1 - 2/D) + eta_V)`, `a = eta - b/(D+2)`. (In 2D without bulk
    /// viscosity, Morris's form: `a = eta`, `b = 0`.)
    pub fn one_pass_weights(&self, dimension: usize) -> (f64, f64) {
        let d = dimension as f64;
        let b = 0.5 * (d + 2.0) * (self.shear * (1.0 - 2.0 / d) + self.bulk);
        (self.shear - b / (d + 2.0), b)
    }

    /// Checks the coefficients for `dimension` dimensions.
    pub fn validate(&self, dimension: usize) -> Result<()> {
        if !(self.shear.is_finite() && self.shear >= 0.0) {
            return Err(CoreError::invalid(
                "model.viscosity.shear",
                format!("a finite shear viscosity >= 0, got {}", self.shear),
            ));
        }
        if !(self.bulk.is_finite() && self.bulk >= 0.0) {
            return Err(CoreError::invalid(
                "model.viscosity.bulk",
                format!("a finite bulk viscosity >= 0, got {}", self.bulk),
            ));
        }
        // The one-pass pair weight across e_ij is `a`; a negative one would make the
        // transverse velocity difference grow (and heat negative).
        let (a, _) = self.one_pass_weights(dimension);
        if self.operator == ViscousOperator::OnePass && dimension >= 2 && a < 0.0 {
            return Err(CoreError::invalid(
                "model.viscosity.bulk",
                format!(
                    "at most {} x the shear viscosity with the one-pass operator in {dimension}D (its transverse pair weight eta - b/(D+2) must be >= 0), got bulk {} with shear {}",
                    (0.5 + 1.0 / dimension as f64) * 2.0,
                    self.bulk,
                    self.shear
                ),
            ));
        }
        Ok(())
    }
}

/// Monaghan's artificial viscosity (Monaghan and Gingold 1983; Monaghan 1992), a pair
/// pressure `Pi_ij` acting only between approaching particles (`model.artificial_viscosity`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArtificialViscosity {
    /// The linear (bulk-viscosity-like) coefficient, `>= 0` (usually 1).
    pub alpha: f64,
    /// The quadratic (von Neumann-Richtmyer) coefficient, `>= 0` (usually 2).
    pub beta: f64,
    /// Keeps `mu_ij` finite for close pairs: `r^2 + epsilon hs^2`, `> 0` (default 0.01).
    #[serde(default = "default_epsilon")]
    pub epsilon: f64,
}

fn default_epsilon() -> f64 {
    0.01
}

impl ArtificialViscosity {
    /// The smoothing length in `mu_ij` for a Lucy support `h`: `h/2`. Monaghan's `h` is
    /// that of kernels with support `2h` (the cubic spline), so `h/2` gives the same
    /// support; it also nearly matches the second moment (the 1D Lucy kernel's variance is
    /// `2 h^2/21`, the cubic spline's `h_M^2/3`, equal at `h_M = 0.53 h`).
    pub fn smoothing_length(h: f64) -> f64 {
        0.5 * h
    }

    /// Checks the coefficients.
    pub fn validate(&self) -> Result<()> {
        for (name, value) in [("alpha", self.alpha), ("beta", self.beta)] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(CoreError::invalid(
                    format!("model.artificial_viscosity.{name}"),
                    format!("a finite coefficient >= 0, got {value}"),
                ));
            }
        }
        if !(self.epsilon.is_finite() && self.epsilon > 0.0) {
            return Err(CoreError::invalid(
                "model.artificial_viscosity.epsilon",
                format!("a finite epsilon > 0, got {}", self.epsilon),
            ));
        }
        Ok(())
    }
}

/// Heat conduction (`model.conduction`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Conduction {
    /// Heat conductivity `kappa >= 0`.
    pub kappa: f64,
    /// The discretisation (default two-pass: the SPH temperature gradient, then the flux's
    /// divergence; `one-pass`: Brookshaw's pair sum `2 kappa m_j (w'/r)(T_i - T_j)/(rho_i rho_j)`,
    /// which damps every lattice mode of the temperature, the row mode `T = (-1)^row` too).
    #[serde(default)]
    pub operator: ViscousOperator,
}

impl Conduction {
    /// `Ok` for a finite conductivity `>= 0`.
    pub fn validate_kappa(kappa: f64) -> Result<()> {
        if kappa.is_finite() && kappa >= 0.0 {
            Ok(())
        } else {
            Err(CoreError::invalid("model.conduction.kappa", format!("a finite conductivity >= 0, got {kappa}")))
        }
    }
}

/// A drag `-v/time` (`model.damping`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Damping {
    /// The damping time.
    pub time: f64,
}

impl Damping {
    /// `Ok` for a finite damping time `> 0`.
    pub fn validate_time(time: f64) -> Result<()> {
        if time.is_finite() && time > 0.0 {
            Ok(())
        } else {
            Err(CoreError::invalid("model.damping", format!("a finite damping time > 0, got {time}")))
        }
    }
}

/// `Ok` for gravity with finite components.
pub fn validate_gravity(gravity: &[f64]) -> Result<()> {
    if gravity.iter().any(|c| !c.is_finite()) {
        return Err(CoreError::invalid("model.gravity", format!("finite components, got {gravity:?}")));
    }
    Ok(())
}

/// One image wall, `model.walls.lower` or `model.walls.upper`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// The wall's velocity, one component per axis (default at rest); 0 along the normal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Vec<f64>>,
    /// The wall's temperature (default: an adiabatic wall).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<f64>,
    /// A free-slip wall (images mirror the velocity; default false: no slip). Exclusive
    /// with `velocity`.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub slip: bool,
}

/// `model.walls`: image-particle walls at the ends of one walled axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallsSpec {
    /// The axis (0, 1 or 2).
    pub axis: usize,
    /// The wall at the lower end (absent: no images there).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lower: Option<WallSpec>,
    /// The wall at the upper end (absent: no images there).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper: Option<WallSpec>,
    /// How a wall with a temperature sets its images' temperature (default `linear`).
    #[serde(default, skip_serializing_if = "ImageTemperature::is_linear")]
    pub image_temperature: ImageTemperature,
}

/// The image temperature rule of walls with a temperature (`model.walls.image_temperature`,
/// THEORY.md 9.4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ImageTemperature {
    /// `2 T_w - T`: the linear continuation of the profile across the wall; negative (and the
    /// run stops) for a source hotter than `2 T_w`.
    #[default]
    Linear,
    /// `2 T_w - T` up to `T = 3 T_w/2`, then `T_w^2/(4 (T - T_w))`, which joins the line with
    /// the same value and slope and stays positive however hot the source.
    Positive,
    /// `T_w^2/T`: the line in `ln T` (the geometric mean of a particle and its image is `T_w`),
    /// positive for every source; equal to `2 T_w - T` to first order in `T - T_w`.
    Geometric,
    /// The image's specific energy (so its pressure) from the positive rule, but the heat it
    /// exchanges by conduction from `2 T_w - T`, the linear continuation, whatever its sign: a
    /// conduction temperature enters no equation of state, so it may be negative, and the
    /// pair's mean at the wall is `T_w` for every source.
    Split,
}

impl ImageTemperature {
    /// Whether this is the default rule (`2 T_w - T`).
    pub fn is_linear(&self) -> bool {
        *self == ImageTemperature::Linear
    }
}

impl WallsSpec {
    /// The walls that have images, with their names.
    pub fn ends(&self) -> impl Iterator<Item = (&'static str, &WallSpec)> {
        [("lower", self.lower.as_ref()), ("upper", self.upper.as_ref())]
            .into_iter()
            .filter_map(|(n, w)| w.map(|w| (n, w)))
    }

    /// Checks the walls in `dimension` dimensions (whether the box has walls on this axis is
    /// checked when the engine is built).
    pub fn validate(&self, dimension: usize) -> Result<()> {
        let axis = self.axis;
        if axis >= dimension {
            return Err(CoreError::invalid("model.walls.axis", format!("an axis below {dimension}, got {axis}")));
        }
        if self.lower.is_none() && self.upper.is_none() {
            return Err(CoreError::invalid("model.walls", "a `lower` or an `upper` wall (or both), got neither"));
        }
        for (name, wall) in self.ends() {
            let velocity = wall.velocity.clone().unwrap_or_else(|| vec![0.0; dimension]);
            if velocity.len() != dimension {
                return Err(CoreError::invalid(
                    format!("model.walls.{name}.velocity"),
                    format!("{dimension} components, got {}", velocity.len()),
                ));
            }
            check_wall(name, axis, &velocity, wall.temperature, wall.slip)?;
        }
        Ok(())
    }
}

/// Checks one image wall (`name` is `lower` or `upper`) on `axis`: a finite temperature > 0
/// if any, no velocity on a slip wall, finite velocity components with none along the normal.
pub fn check_wall(name: &str, axis: usize, velocity: &[f64], temperature: Option<f64>, slip: bool) -> Result<()> {
    if let Some(t) = temperature
        && !(t.is_finite() && t > 0.0)
    {
        return Err(CoreError::invalid(
            format!("model.walls.{name}.temperature"),
            format!("a finite wall temperature > 0, got {t}"),
        ));
    }
    if slip && velocity.iter().any(|&c| c != 0.0) {
        return Err(CoreError::invalid(
            format!("model.walls.{name}.velocity"),
            format!(
                "no velocity on a slip wall (it exerts no tangential stress, so its motion has no effect), got {velocity:?}"
            ),
        ));
    }
    if velocity.iter().any(|c| !c.is_finite()) || velocity.get(axis).is_some_and(|&v| v != 0.0) {
        return Err(CoreError::invalid(
            format!("model.walls.{name}.velocity"),
            format!("finite components, 0 along the wall's normal (axis {axis}), got {velocity:?}"),
        ));
    }
    Ok(())
}

/// How the specific energy starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum InitialEnergy {
    /// Every particle at this specific energy.
    SpecificEnergy(f64),
    /// Every particle at this temperature (`e` from the equation of state at its density).
    Temperature(f64),
    /// Keep `state.specific_energy` as it is.
    AsGiven,
}

impl InitialEnergy {
    /// Checks the value.
    pub fn validate(&self) -> Result<()> {
        match *self {
            InitialEnergy::SpecificEnergy(e) if !e.is_finite() => {
                Err(CoreError::invalid("model.initial_specific_energy", format!("a finite value, got {e}")))
            }
            InitialEnergy::Temperature(t) if !(t.is_finite() && t >= 0.0) => {
                Err(CoreError::invalid("model.initial_temperature", format!("a finite temperature >= 0, got {t}")))
            }
            _ => Ok(()),
        }
    }
}

/// A continuum SPAM model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContinuumModel {
    /// Smoothing length (Lucy kernel support).
    pub h: f64,
    /// The thermal equation of state.
    pub eos: ThermalEosSpec,
    /// Newtonian viscosity, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity: Option<Viscosity>,
    /// Heat conduction, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conduction: Option<Conduction>,
    /// A constant gravitational acceleration, one component per axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<Vec<f64>>,
    /// A drag, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping: Option<Damping>,
    /// Monaghan's artificial viscosity, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub artificial_viscosity: Option<ArtificialViscosity>,
    /// The pressure force's form, if not Hoover's symmetric one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure: Option<PressureSpec>,
    /// Particle shifting, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shifting: Option<Shifting>,
    /// The core potential add-on, if any (against pairing; acts between reals and images).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub core: Option<CoreSpec>,
    /// The density-gradient (surface-energy) add-on, if any (not with image walls).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gradient: Option<GradientSpec>,
    /// Image-particle walls, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub walls: Option<WallsSpec>,
    /// Initial temperature of every particle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_temperature: Option<f64>,
    /// Initial specific energy of every particle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_specific_energy: Option<f64>,
}

/// The message for the density-gradient add-on with image walls.
pub const GRADIENT_WITH_WALLS: &str = "no density-gradient add-on together with image walls (an image's gradient needs neighbours beyond the images kept); use the core add-on, or reflecting walls without images";

impl ContinuumModel {
    /// Whether the model asks for the difference form of the pressure force (`model.pressure`).
    pub fn pressure_difference(&self) -> bool {
        self.pressure.is_some_and(|p| p.form.is_difference())
    }

    /// The neighbour range the model needs: the kernel support or the core range.
    pub fn range(&self) -> f64 {
        self.h.max(self.core.map_or(0.0, |c| c.sigma))
    }

    /// Whether a term that moves or makes heat is on, or a drag: dissipation, so the model is
    /// not Hamiltonian and has no MD twin. Returns the terms that are on, by field and in words.
    pub fn dissipative_terms(&self) -> Vec<(&'static str, &'static str)> {
        let mut terms = Vec::new();
        if self.viscosity.is_some() {
            terms.push(("viscosity", "viscosity"));
        }
        if self.artificial_viscosity.is_some() {
            terms.push(("artificial_viscosity", "artificial viscosity"));
        }
        if self.conduction.is_some() {
            terms.push(("conduction", "heat conduction"));
        }
        if self.damping.is_some() {
            terms.push(("damping", "velocity damping"));
        }
        terms
    }

    /// How the specific energy starts; `from_lattice` says the state has no energies of its own.
    pub fn initial_energy(&self, from_lattice: bool) -> Result<InitialEnergy> {
        let initial = match (self.initial_temperature, self.initial_specific_energy) {
            (Some(_), Some(_)) => {
                return Err(CoreError::invalid(
                    "model.initial_temperature",
                    "either `initial_temperature` or `initial_specific_energy`, not both",
                ));
            }
            (Some(t), None) => InitialEnergy::Temperature(t),
            (None, Some(e)) => InitialEnergy::SpecificEnergy(e),
            (None, None) if from_lattice => {
                return Err(CoreError::invalid(
                    "model.initial_temperature",
                    "an `initial_temperature` or `initial_specific_energy` for a scene that starts from a lattice",
                ));
            }
            (None, None) => InitialEnergy::AsGiven,
        };
        initial.validate()?;
        Ok(initial)
    }
}

impl ModelSpec for ContinuumModel {
    fn kind_name(&self) -> &'static str {
        "continuum"
    }
    fn h(&self) -> Option<f64> {
        Some(self.h)
    }
    /// Checks every parameter that needs neither the box nor a file.
    fn validate(&self, dimension: usize) -> Result<()> {
        model_kernel(dimension, self.h)?;
        self.eos.validate()?;
        if let Some(v) = &self.viscosity {
            v.validate(dimension)?;
        }
        if let Some(av) = &self.artificial_viscosity {
            av.validate()?;
        }
        if let Some(c) = &self.conduction {
            Conduction::validate_kappa(c.kappa)?;
        }
        if let Some(g) = &self.gravity {
            if g.len() != dimension {
                return Err(CoreError::invalid(
                    "model.gravity",
                    format!("{dimension} components (one per axis), got {}", g.len()),
                ));
            }
            validate_gravity(g)?;
        }
        if let Some(d) = &self.damping {
            Damping::validate_time(d.time)?;
        }
        if let Some(s) = &self.shifting {
            Shifting::validate_diffusivity(s.diffusivity)?;
        }
        if let Some(w) = &self.walls {
            w.validate(dimension)?;
            if self.gradient.is_some() {
                return Err(CoreError::invalid("model.gradient", GRADIENT_WITH_WALLS));
            }
        }
        self.initial_energy(false)?;
        validate_addons(self.core.as_ref(), self.gradient.as_ref())
    }
}
