//! The deck's data file and input script.

use super::PairSection;
use isomorph_core::geometry::SimulationBox;
use isomorph_core::scene::Scene;
use isomorph_core::state::ParticleState;
use std::fmt::Write as _;

pub fn data_file<const D: usize>(
    scene: &Scene,
    state: &ParticleState<D>,
    bx: &SimulationBox<D>,
    types: &[f64],
) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "LAMMPS data file written by isomorph export-lammps (scene {})\n",
        scene.name.as_deref().unwrap_or("unnamed")
    );
    let _ = writeln!(out, "{} atoms\n{} atom types\n", state.len(), types.len());
    let names = ["x", "y", "z"];
    for a in 0..3 {
        let (lo, hi) = if a < D { (bx.lower()[a], bx.upper()[a]) } else { (-0.5, 0.5) };
        let _ = writeln!(out, "{lo:?} {hi:?} {0}lo {0}hi", names[a]);
    }
    let _ = writeln!(out, "\nMasses\n");
    for (t, m) in types.iter().enumerate() {
        let _ = writeln!(out, "{} {m:?}", t + 1);
    }
    let _ = writeln!(out, "\nAtoms # atomic\n");
    for i in 0..state.len() {
        let mut x = state.positions[i];
        bx.wrap(&mut x);
        let t = types.iter().position(|&m| m == state.masses[i]).unwrap_or(0) + 1;
        let _ = write!(out, "{} {t}", i + 1);
        for a in 0..3 {
            let _ = write!(out, " {:?}", if a < D { x[a] } else { 0.0 });
        }
        let _ = writeln!(out);
    }
    let _ = writeln!(out, "\nVelocities\n");
    for i in 0..state.len() {
        let v = state.velocities[i];
        let _ = write!(out, "{}", i + 1);
        for a in 0..3 {
            let _ = write!(out, " {:?}", if a < D { v[a] } else { 0.0 });
        }
        let _ = writeln!(out);
    }
    out
}

pub fn input_script<const D: usize>(scene: &Scene, bx: &SimulationBox<D>, pair: &PairSection) -> String {
    let mut out = String::new();
    let boundary: Vec<&str> = (0..3).map(|a| if a < D { bx.boundaries()[a].lammps_letter() } else { "p" }).collect();
    let _ = writeln!(
        out,
        "# LAMMPS input written by isomorph export-lammps for scene {}\n\
         # Runs unchanged with `lmp -in in.isomorph` or `mpirun -np K lmp -in in.isomorph`.\n",
        scene.name.as_deref().unwrap_or("unnamed")
    );
    let _ = writeln!(out, "units lj\ndimension {D}\nboundary {}\natom_style atomic", boundary.join(" "));
    let _ =
        writeln!(out, "# Keep atoms in input order, so dumps compare line by line.\natom_modify map array sort 0 0.0");
    let _ = writeln!(out, "read_data atoms.data\n");
    let _ = writeln!(out, "{}", pair.comment);
    out.push_str(&pair.lines);
    let _ = writeln!(out, "\nneighbor {:?} bin\nneigh_modify every 1 delay 0 check yes\n", scene.neighbour.skin);
    let _ = writeln!(out, "timestep {:?}\nfix integrate all nve", scene.dt);
    if D == 2 {
        let _ = writeln!(out, "fix plane all enforce2d");
    }
    for a in 0..D {
        let kind = bx.boundaries()[a];
        let axis = ["x", "y", "z"][a];
        let faces: Vec<String> = [(kind.has_lower_wall(), "lo"), (kind.has_upper_wall(), "hi")]
            .iter()
            .filter(|(wall, _)| *wall)
            .map(|(_, end)| format!("{axis}{end} EDGE"))
            .collect();
        if !faces.is_empty() {
            let _ = writeln!(out, "fix wall_{axis} all wall/reflect {}", faces.join(" "));
        }
    }
    let every = scene.output.thermo_every;
    let frames = if scene.output.every > 0 { scene.output.every } else { scene.steps.max(1) };
    let _ = writeln!(
        out,
        "\n# LAMMPS's temp uses D N - D degrees of freedom (isomorph's D N); press is (2 KE + virial)/(D V) in both,\n\
         # V the box's volume (shrink-wrapped along open axes here, the scene's box in isomorph).\n\
         compute pe_atom all pe/atom\nthermo_style custom step temp pe ke etotal press vol\nthermo_modify norm no format float %20.15g\nthermo {every}\n\
         dump frames all custom {frames} dump.lammpstrj id type x y z vx vy vz fx fy fz c_pe_atom\n\
         dump_modify frames format float %20.15g sort id\n\nrun {}",
        scene.steps
    );
    out
}
