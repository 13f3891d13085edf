//! Bad input gets one clear message naming the key and what is allowed, a
//! non-zero exit, and no output; `plan` shows the fields a scene calls for.

mod common;
use common::*;

/// Run `porocontact run` on a broken scene: exit code 2, one message on
/// stderr that contains `expect`, and no output folder.
fn rejected(name: &str, scene: &str, expect: &[&str]) {
    let dir = workdir(name);
    let path = dir.join("scene.toml");
    std::fs::write(&path, scene).unwrap();
    let out = dir.join("out");
    let o = porocontact(1, &["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{name}: expected exit code 2, stderr: {err}");
    for e in expect {
        assert!(err.contains(e), "{name}: message `{err}` does not contain `{e}`");
    }
    assert_eq!(err.trim().lines().count(), 1, "{name}: expected one line, got {err}");
    assert!(!out.exists(), "{name}: an output folder was written for a rejected scene");
}

#[test]
fn nonphysical_values_are_rejected_before_any_output() {
    let m = config("mandel.toml");
    rejected(
        "neg_g",
        &edit(&m, "shear_modulus = 1.0e6", "shear_modulus = -1.0e6"),
        &["`material.shear_modulus`", "> 0", "line 15"],
    );
    rejected("nu_half", &edit(&m, "poisson_ratio = 0.2", "poisson_ratio = 0.5"), &["`material.poisson_ratio`", "(-1, 0.5)"]);
    rejected("nu_low", &edit(&m, "poisson_ratio = 0.2", "poisson_ratio = -1.2"), &["`material.poisson_ratio`"]);
    rejected("neg_k", &edit(&m, "permeability = 1.0e-12", "permeability = -1.0"), &["`material.permeability`", ">= 0"]);
    rejected("inverted_box", &edit(&m, "x = [0.0, 1.0]", "x = [1.0, 0.0]"), &["`mesh.x`", "min < max"]);
    rejected("empty_mesh", &edit(&m, "h_min = 0.05", "h_min = 0.0"), &["`mesh.h_min`"]);
    rejected("zero_steps", &edit(&m, "steps = 40", "steps = 0"), &["`time.stage[0].steps`"]);
    rejected("adaptive_no_first", &edit(&m, "spacing = \"geometric\"\nfirst_step = 0.01", "spacing = \"adaptive\""), &["`time.stage[0].first_step`", "required"]);
    rejected("bad_tolerance", &edit(&m, "spacing = \"geometric\"", "spacing = \"adaptive\"\ntolerance = 2.0"), &["`time.stage[0].tolerance`", "(0, 1)"]);
}

#[test]
fn unknown_missing_and_mistyped_keys_are_rejected() {
    let m = config("mandel.toml");
    rejected("unknown_key", &edit(&m, "poisson_ratio = 0.2", "poisson_ratio = 0.2\nyoung = 1.0"), &["unknown field `young`", "line 17"]);
    rejected("missing_key", &edit(&m, "fluid_viscosity = 1.0e-3     # Pa s   -> D = 2.667e-3 m^2/s, a^2/D = 375 s\n", ""), &["`material.fluid_viscosity`", "required"]);
    rejected("wrong_type", &edit(&m, "steps = 40", "steps = \"forty\""), &["invalid type"]);
    rejected("bad_choice", &edit(&m, "elements = \"Q2Q1\"", "elements = \"P2P1\""), &["`mesh.elements`", "Q2Q1, Q1Q1"]);
    rejected("bad_fluid", &edit(&m, "fluid = \"drained\"", "fluid = \"wet\""), &["`boundary.right.fluid`", "drained, impermeable"]);
}

#[test]
fn a_missing_scene_file_is_reported() {
    let o = porocontact(1, &["run", "/nonexistent/scene.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("cannot read scene file"));
}

#[test]
fn plan_shows_only_the_fields_the_scene_calls_for() {
    let dir = workdir("plan");
    for (name, pressure) in [("terzaghi.toml", true), ("terzaghi_elastic.toml", false)] {
        let path = dir.join(name);
        std::fs::write(&path, config(name)).unwrap();
        let o = porocontact(1, &["plan", path.to_str().unwrap()]);
        assert!(o.status.success());
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains("displacement"), "{text}");
        assert_eq!(text.contains("  pressure "), pressure, "{name}: {text}");
        // Q2 on a 2 x 20 grid: 5 x 41 nodes, 2 components, minus the fixed
        // base (10) and the two roller sides (2 x 40): 410 - 90 = 320
        assert!(text.contains("displacement         320"), "{text}");
        if pressure {
            // Q1 pressure at 3 x 21 vertices, minus the drained top (3)
            assert!(text.contains("pressure              60"), "{text}");
        }
    }
}

#[test]
fn an_earlier_run_is_not_overwritten_without_force() {
    let dir = workdir("force");
    let path = dir.join("scene.toml");
    std::fs::write(&path, edit(&config("terzaghi.toml"), "steps = 20", "steps = 2")).unwrap();
    let out = dir.join("out");
    let args = ["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()];
    assert!(porocontact(1, &args).status.success());
    let before = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let o = porocontact(1, &args);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    assert_eq!(std::fs::read_to_string(out.join("history.csv")).unwrap(), before, "the earlier run is untouched");
    let mut forced = args.to_vec();
    forced.push("--force");
    assert!(porocontact(1, &forced).status.success());
}

#[test]
fn a_bad_elastic_slip_is_refused() {
    // ABAQUS's penalty stick (indenter.elastic_slip / slip_tolerance)
    let r = config("relax.toml");
    let shear = "direction = \"left\"";
    let with = |keys: &str| edit(&r, shear, &format!("{shear}\n{keys}"));
    rejected("slip_without_friction", &with("elastic_slip = 1.0e-6"), &["`indenter.elastic_slip`", "value 1e-6", "needs indenter.friction > 0"]);
    rejected("tolerance_without_friction", &with("slip_tolerance = 0.005"), &["`indenter.slip_tolerance`", "needs indenter.friction > 0"]);
    rejected("slip_both", &with("friction = 0.01\nelastic_slip = 1.0e-6\nslip_tolerance = 0.005"), &["`indenter.slip_tolerance`", "give one"]);
    rejected("slip_negative", &with("friction = 0.01\nelastic_slip = -1.0e-6"), &["`indenter.elastic_slip`", "value -1e-6", "> 0 (m"]);
    rejected("tolerance_above_one", &with("friction = 0.01\nslip_tolerance = 2.0"), &["`indenter.slip_tolerance`", "value 2", "in (0, 1)"]);
    rejected("surface_without_tolerance", &with("friction = 0.01\nelastic_slip = 1.0e-6\nslip_surface = \"top\""), &["`indenter.slip_surface`", "needs indenter.slip_tolerance"]);
    rejected("bad_surface", &with("friction = 0.01\nslip_tolerance = 0.005\nslip_surface = \"bottom\""), &["`indenter.slip_surface`", "window, top"]);
    let steady = config("slide_steady.toml");
    let steady = edit(&steady, "[indenter]", "[indenter]\nfriction = 0.1\nelastic_slip = 1.0e-6");
    rejected("slip_steady", &steady, &["`indenter.elastic_slip`", "not for a steady scene", "every contact node slips"]);
}

#[test]
fn a_bad_force_program_is_refused() {
    // force control: indenter.force in place of indenter.depth
    let r = config("relax.toml");
    let depth = "depth = [[0.0, 0.0], [0.3, 3.0e-3]]                       # 10 mm/s, then held";
    rejected("force_and_depth", &edit(&r, depth, &format!("{depth}\nforce = [[0.0, 0.0], [0.3, 60.0]]")), &["`indenter.force`", "and indenter.depth", "give exactly one"]);
    rejected("no_load", &edit(&r, depth, ""), &["`indenter.depth`", "is required", "indenter.force"]);
    rejected("negative_force", &edit(&r, depth, "force = [[0.0, 0.0], [0.3, -60.0]]"), &["`indenter.force`", "point 1 = [0.3, -60]", "must be > 0"]);
    rejected("zero_force_later", &edit(&r, depth, "force = [[0.0, 0.0], [0.3, 60.0], [1.0, 0.0]]"), &["`indenter.force`", "point 2 = [1, 0]", "not determined"]);
}

#[test]
fn a_bad_sealed_contact_is_refused() {
    let r = config("relax.toml");
    let shear = "direction = \"left\"";
    rejected("sealed_bad_value", &edit(&r, shear, &format!("{shear}\ndrainage = \"wet\"")), &["`indenter.drainage`", "drained, sealed"]);
    let closed = edit(&r, "[boundary.top]\nsolid = \"free\"\nfluid = \"drained\"", "[boundary.top]\nsolid = \"free\"\nfluid = \"impermeable\"");
    rejected("sealed_impermeable_top", &edit(&closed, shear, &format!("{shear}\ndrainage = \"sealed\"")), &["`indenter.drainage`", "needs boundary.top.fluid = \"drained\""]);
    let e = config("indent_elastic.toml");
    let depth = "depth = [[0.0, 0.0], [0.3, 3.0e-3], [1.0e6, 3.0e-3]]   # m: 10 mm/s to 3 mm, then held";
    rejected("sealed_elastic", &edit(&e, depth, &format!("{depth}\ndrainage = \"sealed\"")), &["`indenter.drainage`", "needs material.model = \"poroelastic\""]);
}
