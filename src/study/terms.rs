//! What a run spends on each term of its model, and the terms a scene switches on to no effect
//! (issue 13 item 4: model no more than a scene needs).

use isomorph_core::model::{CoreSpec, GradientSpec, Model};
use serde::Serialize;

/// One term's share of a run.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct TermTime {
    /// The term, as the engine names it.
    pub term: String,
    /// Wall-clock seconds in it.
    pub seconds: f64,
    /// Its fraction of the stepping time.
    pub share: f64,
}

/// The time a run spent in each active term of its engines' rates.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct TermTimes {
    /// Wall-clock seconds of stepping, the denominator of the shares.
    pub stepping: f64,
    /// Each term the engines timed, summed over stages, in the order first timed.
    pub terms: Vec<TermTime>,
    /// Stepping time outside the timed terms: integration, the run's checks, observers and
    /// output, and handing work to the thread pool (with the list upkeep and energy samples
    /// timed by [`super::counted::timed`]; without it they are here too, and on a small MD
    /// scene they are most of it).
    pub other: f64,
}

impl TermTimes {
    /// Adds one engine's `term_seconds` to the totals.
    pub fn add(&mut self, terms: &[(&'static str, f64)]) {
        for &(name, seconds) in terms {
            match self.terms.iter_mut().find(|t| t.term == name) {
                Some(t) => t.seconds += seconds,
                None => self.terms.push(TermTime { term: name.to_string(), seconds, share: 0.0 }),
            }
        }
    }

    /// Fixes the shares for `stepping` seconds of stepping.
    pub fn finish(&mut self, stepping: f64) {
        self.stepping = stepping;
        let timed: f64 = self.terms.iter().map(|t| t.seconds).sum();
        for t in &mut self.terms {
            t.share = if stepping > 0.0 { t.seconds / stepping } else { 0.0 };
        }
        self.other = (stepping - timed).max(0.0);
    }

    /// `time by term: pair forces 81%, neighbour list 9%, other 10%`, or `None` if no term
    /// was timed.
    pub fn to_text(&self) -> Option<String> {
        if self.terms.is_empty() || self.stepping <= 0.0 {
            return None;
        }
        let mut parts: Vec<String> = self.terms.iter().map(|t| format!("{} {:.0}%", t.term, 100.0 * t.share)).collect();
        let upkeep_timed = self.terms.iter().any(|t| t.term == super::counted::UPKEEP);
        let other = if upkeep_timed {
            "other (integration, checks, output, thread hand-offs)"
        } else {
            "other (integration, list upkeep, energy samples, output)"
        };
        parts.push(format!("{other} {:.0}%", 100.0 * self.other / self.stepping));
        Some(format!("time by term: {}", parts.join(", ")))
    }
}

fn addon_notices(core: Option<&CoreSpec>, gradient: Option<&GradientSpec>, out: &mut Vec<String>) {
    if core.is_some_and(|c| c.eps == 0.0) {
        out.push(
            "notice: model.core has eps = 0: the core potential does nothing but costs a pair pass; remove it".into(),
        );
    }
    if gradient.is_some_and(|g| g.c == 0.0) {
        out.push(
            "notice: model.gradient has c = 0: the density-gradient energy does nothing but costs two pair passes; remove it"
                .into(),
        );
    }
}

/// The terms `model` switches on with coefficients that make them do nothing, each as a
/// notice naming the field: they cost pair work and change no number.
pub fn ineffective_terms(model: &Model) -> Vec<String> {
    let mut out = Vec::new();
    match model {
        Model::Lucy(_) => {}
        Model::Barotropic(m) => addon_notices(m.core.as_ref(), m.gradient.as_ref(), &mut out),
        Model::Eam(m) => addon_notices(m.core.as_ref(), m.gradient.as_ref(), &mut out),
        Model::Continuum(m) => {
            if let Some(v) = m.viscosity
                && v.shear == 0.0
                && v.bulk == 0.0
            {
                out.push(format!(
                    "notice: model.viscosity has shear = bulk = 0: the {} viscous term does nothing but costs {} and makes the energy equation run; remove it",
                    v.operator.name(),
                    if v.operator.name() == "two-pass" { "a velocity-gradient pass" } else { "pair work" }
                ));
            }
            if m.conduction.is_some_and(|c| c.kappa == 0.0) {
                out.push("notice: model.conduction has kappa = 0: conduction does nothing but costs a temperature-gradient pass; remove it".into());
            }
            if m.gravity.as_ref().is_some_and(|g| g.iter().all(|&c| c == 0.0)) {
                out.push("notice: model.gravity is zero: remove it".into());
            }
            if m.artificial_viscosity.is_some_and(|a| a.alpha == 0.0 && a.beta == 0.0) {
                out.push("notice: model.artificial_viscosity has alpha = beta = 0: it does nothing but costs pair work and sound speeds; remove it".into());
            }
            addon_notices(m.core.as_ref(), m.gradient.as_ref(), &mut out);
        }
    }
    out
}
