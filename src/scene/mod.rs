//! The scene: what a TOML file describes (material, mesh, boundaries, loading
//! program, time steps, output, solver options), parsed and validated into
//! plain values in SI units.
//!
//! Parsing happens in two layers: `raw` mirrors the file (unknown keys
//! refused, numbers kept with their position in the file), and [`Scene`]
//! holds only validated values. Every rejection names the key, the value,
//! what is allowed, and the line (the [`crate::config`] toolkit, shared with
//! the sweep and study files), so that a user can fix the file in one go.
//!
//! Files: `types` (the validated values), `raw` (the file's layer),
//! `validate` (raw to validated, one function per section), `options` (the
//! PETSc options string), `schedule` (the time steps of the stages).

mod options;
mod raw;
mod schedule;
mod types;
mod validate;

pub use crate::config::ConfigError as SceneError;
pub use crate::mesh::{ElementPair, MeshSpec, Side};
pub use options::parse_options;
pub use schedule::geometric_ratio;
pub use types::*;

impl Scene {
    /// Read and validate a scene file.
    pub fn from_file(path: &std::path::Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            key: String::new(),
            message: format!("cannot read scene file {}: {e}", path.display()),
            line: None,
        })?;
        Scene::from_str(&text)
    }

    /// Parse and validate scene text.
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str) -> Result<Scene, SceneError> {
        let raw: raw::Scene = crate::config::parse(text)?;
        raw.validate(text)
    }
}

#[cfg(test)]
#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = r#"
title = "test"
[material]
model = "poroelastic"
shear_modulus = 1.0e4
poisson_ratio = 0.2
permeability = 1e-9
fluid_viscosity = 1e-3
[mesh]
x = [0.0, 1.0]
y = [0.0, 1.0]
h_min = 0.1
[boundary.left]
solid = "roller"
fluid = "impermeable"
[boundary.right]
solid = "free"
fluid = "drained"
[boundary.bottom]
solid = "roller"
fluid = "impermeable"
[boundary.top]
solid = "plate"
fluid = "impermeable"
plate_force = [[0.0, -1.0]]
[[time.stage]]
until = 1.0
steps = 4
"#;

    #[test]
    fn good_scene_parses_with_derived_values() {
        let s = Scene::from_str(GOOD).unwrap();
        // D = (k/eta) 2G(1-nu)/(1-2nu) = 1e-6 * 2e4 * 0.8 / 0.6
        let d = 1e-6 * 2.0e4 * 0.8 / 0.6;
        assert!((s.material.diffusivity() - d).abs() < 1e-15 * d);
        assert_eq!(s.step_times(), vec![0.25, 0.5, 0.75, 1.0]);
        assert!(s.boundary.plate().is_some());
    }

    fn error_of(text: &str) -> SceneError {
        Scene::from_str(text).expect_err("the scene should be rejected")
    }

    #[test]
    fn rejects_nonphysical_values_naming_key_and_line() {
        let e = error_of(&GOOD.replace("shear_modulus = 1.0e4", "shear_modulus = -3.0"));
        assert_eq!(e.key, "material.shear_modulus");
        assert_eq!(e.line, Some(5));
        assert!(e.message.contains("> 0"), "{e}");
        let e = error_of(&GOOD.replace("poisson_ratio = 0.2", "poisson_ratio = 0.5"));
        assert_eq!(e.key, "material.poisson_ratio");
        assert!(e.message.contains("(-1, 0.5)"));
        let e = error_of(&GOOD.replace("permeability = 1e-9", "permeability = -1e-9"));
        assert_eq!(e.key, "material.permeability");
        let e = error_of(&GOOD.replace("x = [0.0, 1.0]", "x = [1.0, 0.0]"));
        assert_eq!(e.key, "mesh.x");
        let e = error_of(&GOOD.replace("h_min = 0.1", "h_min = 0.0"));
        assert_eq!(e.key, "mesh.h_min");
        let e = error_of(&GOOD.replace("steps = 4", "steps = 0"));
        assert_eq!(e.key, "time.stage[0].steps");
    }

    #[test]
    fn rejects_unknown_keys_and_wrong_types_with_line() {
        let e = error_of(&GOOD.replace("poisson_ratio = 0.2", "poisson_ratio = 0.2\nyoungs_modulus = 3.0"));
        assert!(e.message.contains("unknown field `youngs_modulus`"), "{e}");
        assert_eq!(e.line, Some(7));
        let e = error_of(&GOOD.replace("steps = 4", "steps = \"four\""));
        assert!(e.message.contains("invalid type"), "{e}");
        let e = error_of(&GOOD.replace("solid = \"free\"", "solid = \"glued\""));
        assert_eq!(e.key, "boundary.right.solid");
        assert!(e.message.contains("fixed, roller, free, traction, plate"));
    }

    #[test]
    fn type_errors_and_missing_keys_name_the_dotted_key() {
        let e = error_of(&GOOD.replace("steps = 4", "steps = \"four\""));
        assert_eq!(e.key, "time.stage[0].steps", "{e}");
        let e = error_of(&GOOD.replace("h_min = 0.1\n", ""));
        assert_eq!(e.key, "mesh.h_min", "{e}");
        let e = error_of(&GOOD.replace("until = 1.0\n", ""));
        assert_eq!(e.key, "time.stage[0].until", "{e}");
        let e = error_of(&GOOD.replace("poisson_ratio = 0.2", "poisson_ratio = 0.2\nyoung = 1"));
        assert_eq!(e.key, "material.young", "{e}");
        let e = error_of(&GOOD.replace("title = \"test\"\n", "title = \"test\"\nsolver = 3\n"));
        assert_eq!(e.key, "solver", "{e}");
        // a syntax error: the key on the error's line, under its table
        let e = error_of(&GOOD.replace("h_min = 0.1", "h_min = 0.1.2"));
        assert_eq!(e.key, "mesh.h_min", "{e}");
        assert_eq!(e.line, Some(12));
    }

    #[test]
    fn a_third_number_in_a_pair_is_refused() {
        let e = error_of(&GOOD.replace("x = [0.0, 1.0]", "x = [0.0, 1.0, 2.0]"));
        assert_eq!(e.key, "mesh.x", "{e}");
        assert!(e.message.contains("two numbers"), "{e}");
        let e = error_of(&GOOD.replace("plate_force = [[0.0, -1.0]]", "plate_force = [[0.0, -1.0, 5.0]]"));
        assert_eq!(e.key, "boundary.top.plate_force", "{e}");
    }

    #[test]
    fn a_fine_box_too_fine_to_build_is_refused_before_it_is_built() {
        // 1e12 elements along x: counted, not allocated
        let text = GOOD.replace("x = [0.0, 1.0]", "x = [0.0, 1.0e6]").replace("h_min = 0.1", "h_min = 1.0e-6");
        let e = error_of(&text);
        assert_eq!(e.key, "mesh.h_min", "{e}");
        assert!(e.message.contains("at most 20000000"), "{e}");
    }

    #[test]
    fn rejects_missing_keys() {
        let e = error_of(&GOOD.replace("fluid_viscosity = 1e-3\n", ""));
        assert_eq!(e.key, "material.fluid_viscosity");
        let e = error_of(&GOOD.replace("fluid = \"drained\"\n", ""));
        assert_eq!(e.key, "boundary.right.fluid");
        let e = error_of(&GOOD.replace("h_min = 0.1\n", ""));
        assert!(e.message.contains("missing field `h_min`"), "{e}");
    }

    #[test]
    fn elastic_scene_refuses_fluid_keys() {
        let text = GOOD
            .replace("model = \"poroelastic\"", "model = \"elastic\"")
            .replace("permeability = 1e-9\n", "")
            .replace("fluid_viscosity = 1e-3\n", "");
        let e = error_of(&text);
        assert!(e.key.ends_with(".fluid"), "{e}");
    }

    #[test]
    fn geometric_steps_reach_the_end() {
        let text = GOOD.replace("steps = 4", "steps = 30\nspacing = \"geometric\"\nfirst_step = 1e-5");
        let s = Scene::from_str(&text).unwrap();
        let t = s.step_times();
        assert_eq!(t.len(), 30);
        assert!((t[0] - 1e-5).abs() < 1e-18);
        assert_eq!(*t.last().unwrap(), 1.0);
        // constant ratio between consecutive steps
        let r1 = (t[2] - t[1]) / (t[1] - t[0]);
        let r2 = (t[20] - t[19]) / (t[19] - t[18]);
        assert!((r1 - r2).abs() < 1e-9 * r1);
    }

    #[test]
    fn options_string_is_split_into_pairs() {
        let o = parse_options("-pc_type lu -ksp_monitor -snes_rtol 1e-9 -x -1").unwrap();
        assert_eq!(
            o,
            vec![
                ("-pc_type".into(), "lu".into()),
                ("-ksp_monitor".into(), "".into()),
                ("-snes_rtol".into(), "1e-9".into()),
                ("-x".into(), "-1".into())
            ]
        );
        assert!(parse_options("pc_type lu").is_err());
    }

    #[test]
    fn program_interpolates_and_holds() {
        let p = Program {
            points: vec![(0.0, 0.0), (1.0, 2.0), (3.0, 2.0)],
        };
        assert_eq!(p.value(0.5), 1.0);
        assert_eq!(p.value(2.0), 2.0);
        assert_eq!(p.value(10.0), 2.0);
    }
}
