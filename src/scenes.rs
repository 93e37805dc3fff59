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
  "neighbour": { "skin": 0.3, "list": "full" },
  "output": { "every": 0, "thermo_every": 10, "formats": ["extxyz"] }
}"#;

/// Names of the built-in scenes.
pub const NAMES: &[&str] = &["lucy"];

/// A built-in scene by name.
pub fn builtin(name: &str) -> Result<Scene> {
    let text = match name {
        "lucy" => LUCY,
        other => {
            return Err(isomorph_core::CoreError::invalid(
                "scene",
                format!("a built-in scene name ({}), got {other:?}", NAMES.join(", ")),
            ));
        }
    };
    Scene::from_json(text, &format!("built-in scene {name}"))
}
