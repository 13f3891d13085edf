//! The `[solver] options` string of a scene, split into PETSc options.

/// Split "-a 1 -b -c x" into (name, value) pairs; a name followed by
/// another name (or nothing) is a flag.
pub fn parse_options(s: &str) -> Result<Vec<(String, String)>, String> {
    let words: Vec<&str> = s.split_whitespace().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < words.len() {
        let w = words[i];
        if !w.starts_with('-') || w.len() < 2 || w.parse::<f64>().is_ok() {
            return Err(format!("\"{w}\" is not an option name: options look like \"-pc_type lu -ksp_rtol 1e-8\""));
        }
        let value = match words.get(i + 1) {
            Some(v) if !v.starts_with('-') || v.parse::<f64>().is_ok() => {
                i += 1;
                v.to_string()
            }
            _ => String::new(),
        };
        out.push((w.to_string(), value));
        i += 1;
    }
    Ok(out)
}
