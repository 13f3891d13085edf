//! No input makes the scene parser and validator panic, and every rejection
//! names what to fix: the dotted key (and the line), or, for text that is
//! not TOML at all, the line.
//!
//! Inputs: random bytes; random strings of TOML-like tokens (to get past
//! the first character); and, the most useful, the scenes of configs/
//! mutated one to three times: a key dropped, renamed, duplicated or
//! moved, a value replaced by a wrong type, NaN, an infinity, a negative,
//! huge or tiny number, an array of the wrong length, the time stages put
//! out of order, the text cut short. Accepted mutants also go through the
//! memory estimate `run` checks before it allocates anything.

use porocontact::driver::estimate_scene_memory_mib;
use porocontact::scene::Scene;
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// The scenes of configs/ (the sweep file is not a scene).
fn scenes() -> Vec<(String, String)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs");
    let mut out: Vec<(String, String)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        // sweep_*.toml and study_*.toml are batch files, not scenes
        .filter(|p| p.extension().is_some_and(|e| e == "toml") && !["sweep", "study"].iter().any(|b| p.file_name().unwrap().to_string_lossy().starts_with(b)))
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read_to_string(&p).unwrap()))
        .collect();
    out.sort();
    assert!(out.len() >= 5, "configs/ has {} scenes", out.len());
    for (name, text) in &out {
        Scene::from_str(text).unwrap_or_else(|e| panic!("configs/{name} itself is rejected: {e}"));
    }
    out
}

/// Values that a careless or hostile scene could hold.
const VALUES: &[&str] = &[
    "nan", "-nan", "inf", "-inf", "-1.0", "-1", "0", "0.0", "-0.0", "1", "0.5", "2.0", "1e308", "-1e308", "1e-308", "5e-324",
    "9223372036854775807", "-9223372036854775808", "99999999999999999999", "\"text\"", "\"\"", "\"Q2Q1\"", "\"plate\"", "true",
    "[]", "[1.0]", "[1.0, 2.0, 3.0]", "[2.0, 1.0]", "[nan, 1.0]", "[0.0, inf]", "[[0.0, 1.0]]", "[[0.0, nan]]", "[[1.0, 0.0], [0.0, 1.0]]",
    "[[-1.0, 0.0]]", "[[0.0, 1e300], [1.0, -1e300]]", "[[\"a\", 1.0]]", "[[0.0]]", "{}", "{ a = 1 }", "1979-05-27", "[{ name = \"p\", x = 0.0, y = 0.0 }]",
    "[{ name = \"bad name\", x = 1e9, y = 0.0 }]", "\"-pc_type\"", "\"pc_type lu\"", "\"-ksp_rtol -1\"",
];

#[derive(Debug, Clone)]
enum Mutation {
    Drop(usize),
    Duplicate(usize),
    Swap(usize, usize),
    SetValue(usize, usize),
    SetNumber(usize, f64),
    Scale(usize, f64),
    Rename(usize),
    ReverseStages,
    Insert(usize, usize, usize),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let i = 0usize..1000;
    prop_oneof![
        i.clone().prop_map(Mutation::Drop),
        i.clone().prop_map(Mutation::Duplicate),
        (i.clone(), i.clone()).prop_map(|(a, b)| Mutation::Swap(a, b)),
        (i.clone(), 0..VALUES.len()).prop_map(|(a, v)| Mutation::SetValue(a, v)),
        (i.clone(), any::<f64>()).prop_map(|(a, x)| Mutation::SetNumber(a, x)),
        (i.clone(), prop_oneof![Just(-1.0), Just(1e6), Just(1e-6), Just(1e100), Just(0.5), Just(2.0)]).prop_map(|(a, f)| Mutation::Scale(a, f)),
        i.clone().prop_map(Mutation::Rename),
        Just(Mutation::ReverseStages),
        (i.clone(), i.clone(), 0..VALUES.len()).prop_map(|(a, k, v)| Mutation::Insert(a, k, v)),
        (0usize..100_000).prop_map(Mutation::Truncate),
    ]
}

/// The `key = value` lines of a scene (their indices).
fn assignments(lines: &[String]) -> Vec<usize> {
    lines.iter().enumerate().filter(|(_, l)| !l.trim_start().starts_with('#') && l.contains('=')).map(|(i, _)| i).collect()
}

fn set_value(line: &str, value: &str) -> String {
    let (key, _) = line.split_once('=').unwrap();
    format!("{key}= {value}")
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let keyed = assignments(&lines);
    if lines.is_empty() {
        return text.to_string();
    }
    let any = |i: usize| i % lines.len();
    let key = |i: usize| if keyed.is_empty() { i % lines.len() } else { keyed[i % keyed.len()] };
    match *m {
        Mutation::Drop(i) => {
            lines.remove(any(i));
        }
        Mutation::Duplicate(i) => {
            let l = lines[any(i)].clone();
            lines.insert(any(i), l);
        }
        Mutation::Swap(a, b) => {
            let (a, b) = (any(a), any(b));
            lines.swap(a, b);
        }
        Mutation::SetValue(i, v) => {
            let k = key(i);
            if lines[k].contains('=') {
                lines[k] = set_value(&lines[k], VALUES[v]);
            }
        }
        Mutation::SetNumber(i, x) => {
            let k = key(i);
            if lines[k].contains('=') {
                // TOML spells the non-finite numbers nan and inf
                let v = if x.is_nan() { "nan".to_string() } else if x.is_infinite() { if x > 0.0 { "inf".into() } else { "-inf".into() } } else { format!("{x:e}") };
                lines[k] = set_value(&lines[k], &v);
            }
        }
        Mutation::Scale(i, f) => {
            let k = key(i);
            if let Some((name, value)) = lines[k].split_once('=') {
                let value = value.split('#').next().unwrap().trim();
                if let Ok(x) = value.parse::<f64>() {
                    lines[k] = format!("{name}= {:e}", x * f);
                }
            }
        }
        Mutation::Rename(i) => {
            let k = key(i);
            if let Some((name, value)) = lines[k].clone().split_once('=') {
                lines[k] = format!("{}_x ={value}", name.trim_end());
            }
        }
        Mutation::ReverseStages => {
            // the [[time.stage]] blocks in reverse order: stage ends decrease
            let starts: Vec<usize> = lines.iter().enumerate().filter(|(_, l)| l.starts_with("[[time.stage]]")).map(|(i, _)| i).collect();
            if starts.len() > 1 {
                let end = lines[*starts.last().unwrap() + 1..]
                    .iter()
                    .position(|l| l.starts_with('['))
                    .map_or(lines.len(), |p| p + starts.last().unwrap() + 1);
                let mut blocks: Vec<Vec<String>> = Vec::new();
                for (n, &s) in starts.iter().enumerate() {
                    let e = starts.get(n + 1).copied().unwrap_or(end);
                    blocks.push(lines[s..e].to_vec());
                }
                blocks.reverse();
                let tail = lines.split_off(end);
                lines.truncate(starts[0]);
                lines.extend(blocks.into_iter().flatten());
                lines.extend(tail);
            }
        }
        Mutation::Insert(i, k, v) => {
            let name = lines[key(k)].split('=').next().unwrap_or("x").trim().to_string();
            lines.insert(any(i), format!("{name} = {}", VALUES[v]));
        }
        Mutation::Truncate(n) => {
            let mut cut = n % (text.len() + 1);
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            return text[..cut].to_string();
        }
    }
    lines.join("\n") + "\n"
}

/// Parse and validate `text`: Ok, or an error that names what to fix; never a panic.
fn check(text: &str) -> Result<(), TestCaseError> {
    let result = std::panic::catch_unwind(|| Scene::from_str(text));
    let Ok(result) = result else {
        return Err(TestCaseError::fail(format!("the parser panicked on:\n{text}")));
    };
    match result {
        Ok(scene) => {
            let mib = std::panic::catch_unwind(|| estimate_scene_memory_mib(&scene));
            prop_assert!(mib.is_ok(), "the memory estimate panicked on an accepted scene:\n{text}");
        }
        Err(e) => {
            let shown = e.to_string();
            if text.parse::<toml::Table>().is_ok() {
                // valid TOML: the rejection names the key, as the user wrote it
                prop_assert!(!e.key.is_empty(), "a rejection without a key: {shown}\n--- scene ---\n{text}");
                prop_assert!(shown.contains(&format!("`{}`", e.key)), "the message does not show the key: {shown}");
            } else {
                prop_assert!(e.line.is_some(), "a syntax error without a line: {shown}\n--- scene ---\n{text}");
            }
        }
    }
    Ok(())
}

fn config() -> ProptestConfig {
    // no regression files written into the tree; a fixed number of cases
    ProptestConfig { cases: 1500, failure_persistence: None, ..ProptestConfig::default() }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn mutated_configs_are_accepted_or_rejected_by_key(which in 0usize..100, ms in proptest::collection::vec(mutation(), 1..4)) {
        let all = scenes();
        let (_, text) = &all[which % all.len()];
        let mut t = text.clone();
        for m in &ms {
            t = apply(&t, m);
        }
        check(&t)?;
    }

    #[test]
    fn random_bytes_do_not_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600)) {
        check(&String::from_utf8_lossy(&bytes))?;
    }

    #[test]
    fn random_toml_like_text_does_not_panic(tokens in proptest::collection::vec(0usize..40, 0..120)) {
        const T: &[&str] = &[
            "[", "]", "[[", "]]", "=", "\n", ",", "{", "}", ".", "\"", " ", "material", "mesh", "boundary", "time", "stage", "output",
            "indenter", "model", "\"poroelastic\"", "shear_modulus", "h_min", "x", "y", "until", "steps", "1.0", "-1", "nan", "1e400",
            "[0.0, 1.0]", "left", "solid", "\"fixed\"", "depth", "[[0.0, 0.0]]", "#", "probes", "true",
        ];
        let text: String = tokens.iter().map(|&i| T[i]).collect();
        check(&text)?;
    }
}

#[test]
fn deeply_nested_arrays_are_refused_not_a_stack_overflow() {
    // alone, and as the value of a key of a valid scene: refused by the
    // parser's recursion limit, naming the key, not a stack overflow
    let (_, scene) = scenes().into_iter().find(|(name, _)| name == "mandel.toml").unwrap();
    let h_min = scene.lines().find(|l| l.starts_with("h_min = ")).unwrap().to_string();
    for depth in [100, 10_000] {
        let nested = format!("{}{}", "[".repeat(depth), "]".repeat(depth));
        for (text, key) in [(format!("x = {nested}\n"), "x"), (scene.replacen(&h_min, &format!("h_min = {nested}"), 1), "mesh.h_min")] {
            check(&text).unwrap();
            let e = Scene::from_str(&text).err().unwrap_or_else(|| panic!("{depth} nested arrays at `{key}` were accepted"));
            assert_eq!(e.key, key, "{e}");
            assert!(e.message.contains("recursion limit"), "{e}");
        }
    }
}

#[test]
fn every_kind_of_mutation_is_exercised_on_every_scene() {
    // the deterministic sweep behind the random one: each value in each
    // assignment of each scene
    for (name, text) in scenes() {
        let lines: Vec<String> = text.lines().map(String::from).collect();
        for (n, _) in assignments(&lines).iter().enumerate() {
            for v in 0..VALUES.len() {
                let t = apply(&text, &Mutation::SetValue(n, v));
                check(&t).unwrap_or_else(|e| panic!("configs/{name}: {e}"));
            }
            check(&apply(&text, &Mutation::Rename(n))).unwrap();
            check(&apply(&text, &Mutation::Drop(lines.iter().position(|l| *l == lines[assignments(&lines)[n]]).unwrap()))).unwrap();
        }
        check(&apply(&text, &Mutation::ReverseStages)).unwrap();
    }
}
