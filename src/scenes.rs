//! Built-in scenes, so the main commands run with no files at all.

use isomorph_core::Result;
use isomorph_core::scene::Scene;

/// The Lucy-fluid twin: 1600 particles on a triangular lattice at number density 1 in a
/// periodic 2D box, h = 3, m = 1, a gentle thermal start.
pub const LUCY: &str = r#"{
  "name": "lucy",
  "description": "Lucy fluid, P = rho^2/2 (SPAM) or phi = m^2 w (MD), 2D triangular lattice at number density 1",
  "dimension": 2,
  "lattice": { "kind": "triangular", "cells": [40, 40], "number_density": 1.0 },
  "boundaries": ["periodic", "periodic"],
  "mass": 1.0,
  "temperature": 0.05,
  "seed": 2010,
  "engine": "md",
  "model": { "kind": "lucy", "h": 3.0 },
  "integrator": "velocity-verlet",
  "dt": 0.05,
  "steps": 2000,
  "neighbour": { "skin": 0.3, "list": "half" },
  "output": { "every": 0, "thermo_every": 10, "formats": ["extxyz"] }
}"#;

/// The embedded-atom twin: MD with `Phi = sum_i (m/2)(rho_i - rho0)^2` (its embedding in
/// closed form, `F' = m (rho - rho0)`) against its SPAM twin `P = rho^3 - rho0 rho^2`
/// (m = rho0 = 1), 1600 particles on a slightly disordered triangular lattice (so the forces
/// at t = 0 are not zero by symmetry). The two compute `F'` and `P/rho^2` by different
/// arithmetic, so they separate from round-off at the Lyapunov rate.
pub const EAM: &str = r#"{
  "name": "eam",
  "description": "Embedded-atom fluid: SPAM with P = rho^3 - rho0 rho^2 and its MD twin Phi = sum (m/2)(rho_i - rho0)^2, 2D",
  "dimension": 2,
  "lattice": { "kind": "triangular", "cells": [40, 40], "number_density": 1.0, "jitter": 0.05 },
  "boundaries": ["periodic", "periodic"],
  "mass": 1.0,
  "temperature": 0.05,
  "seed": 1998,
  "engine": "md",
  "model": { "kind": "eam", "h": 3.0, "embedding": { "kind": "closed-form", "eos": { "kind": "cubic", "rho0": 1.0 } } },
  "integrator": "velocity-verlet",
  "dt": 0.05,
  "steps": 2000,
  "neighbour": { "skin": 0.3, "list": "half" },
  "output": { "every": 0, "thermo_every": 10, "formats": ["extxyz"] }
}"#;

/// Names of the built-in scenes.
pub const NAMES: &[&str] = &["lucy", "eam"];

/// A built-in scene by name.
pub fn builtin(name: &str) -> Result<Scene> {
    let text = match name {
        "lucy" => LUCY,
        "eam" => EAM,
        other => {
            return Err(isomorph_core::CoreError::invalid(
                "scene",
                format!("a built-in scene name ({}), got {other:?}", NAMES.join(", ")),
            ));
        }
    };
    Scene::from_json(text, &format!("built-in scene {name}"))
}

/// The `model.eos` object for an equation of state named on the command line, with
/// parameters that give sound speed 1 at density 1.
pub fn eos_json(name: &str) -> Result<String> {
    Ok(match name {
        "lucy" => r#"{"kind": "lucy"}"#,
        "cubic" => r#"{"kind": "cubic", "rho0": 1.0}"#,
        "polytrope" => r#"{"kind": "polytrope", "k": 0.3333333333333333, "gamma": 3.0}"#,
        "tait" => r#"{"kind": "tait", "b": 0.14285714285714285, "rho0": 1.0, "gamma": 7.0}"#,
        other => {
            return Err(isomorph_core::CoreError::invalid(
                "--eos",
                format!("lucy, cubic, polytrope or tait (a tabulated EOS needs a scene file), got {other:?}"),
            ));
        }
    }
    .to_string())
}
