//! Where in the scenario text an error is: line and column of a byte
//! offset, and the dotted key of the `key = value` line that holds it.

pub(super) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rsplit('\n')
        .next()
        .map(|l| l.chars().count())
        .unwrap_or(0)
        + 1;
    (line, col)
}

/// The dotted key (`uav.v_max_mps`, `targets[1].rcs_m2`) of the `key = value`
/// line that holds byte `offset`, found from the text: toml's short message
/// of a type error ("invalid type: string, expected f64") does not name it.
/// `None` when that line is not a plain `key = value` line.
pub(super) fn key_at(text: &str, offset: usize) -> Option<String> {
    let before = text.get(..offset.min(text.len()))?;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].split('\n').next().unwrap_or("");
    let bare = |k: &str| {
        !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
    };
    let key = line.split_once('=')?.0.trim();
    if !bare(key) {
        return None;
    }
    // The table of the line: the last header above it; `[[x]]` counts entries.
    let mut table = String::new();
    let mut entries = std::collections::HashMap::<String, usize>::new();
    for l in text[..line_start].lines().map(str::trim) {
        if let Some(name) = l
            .strip_prefix("[[")
            .and_then(|r| r.split_once("]]"))
            .map(|(n, _)| n.trim())
        {
            if bare(name) {
                let i = entries.entry(name.to_string()).or_insert(0);
                table = format!("{name}[{i}]");
                *i += 1;
            }
        } else if let Some(name) = l
            .strip_prefix('[')
            .and_then(|r| r.split_once(']'))
            .map(|(n, _)| n.trim())
        {
            if bare(name) {
                table = name.to_string();
            }
        }
    }
    if table.is_empty() {
        Some(key.to_string())
    } else {
        Some(format!("{table}.{key}"))
    }
}
