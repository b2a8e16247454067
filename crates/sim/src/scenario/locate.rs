//! Where a field is written: the line of a field path (`world.cylinder[1].radius`), and the
//! field at a byte offset (a `toml` error span), for error messages that name file, line and
//! field.

/// 1-based line and column of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map(|i| i + 1).unwrap_or(0) + 1;
    (line, col)
}

/// The field at a byte offset: the enclosing `[table]` header and the key of that line.
pub fn field_at(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let line_start = text[..offset].rfind('\n').map(|i| i + 1).unwrap_or(0);
    let line_end = text[offset..]
        .find('\n')
        .map(|i| offset + i)
        .unwrap_or(text.len());
    let line = text[line_start..line_end].trim();
    let mut table = String::new();
    for l in text[..line_start].lines() {
        let l = l.trim();
        if l.starts_with('[') {
            table = l.trim_matches(|c| c == '[' || c == ']').trim().to_owned();
        }
    }
    if line.starts_with('[') {
        return line
            .trim_matches(|c| c == '[' || c == ']')
            .trim()
            .to_owned();
    }
    let key = line.split('=').next().unwrap_or("").trim();
    match (table.is_empty(), key.is_empty()) {
        (true, _) => key.to_owned(),
        (false, true) => table,
        (false, false) => format!("{table}.{key}"),
    }
}

/// Split `a.b[2].c` into `[("a", None), ("b", Some(2)), ("c", None)]`.
fn split_path(path: &str) -> Vec<(&str, Option<usize>)> {
    path.split('.')
        .map(|seg| match seg.find('[') {
            Some(i) => (
                &seg[..i],
                seg[i + 1..].trim_end_matches(']').parse::<usize>().ok(),
            ),
            None => (seg, None),
        })
        .collect()
}

/// The 1-based line where a field path such as `world.cylinder[1].radius` is written (0 if
/// it cannot be found). Looks for the longest table header that the path starts with, then the
/// next segment as a key in that table (so a field of an inline table gives its key's line).
pub fn locate(text: &str, path: &str) -> usize {
    let segs = split_path(path);
    for k in (0..segs.len()).rev() {
        let names: Vec<&str> = segs[..k].iter().map(|(n, _)| *n).collect();
        let header = names.join(".");
        let want = if k > 0 { segs[k - 1].1 } else { None };
        let key = segs[k].0;
        let sub = if header.is_empty() {
            key.to_owned()
        } else {
            format!("{header}.{key}")
        };
        let mut in_section = header.is_empty();
        let mut count = 0usize;
        for (no, l) in text.lines().enumerate() {
            let t = l.split('#').next().unwrap_or("").trim();
            if t.starts_with('[') {
                let name = t.trim_matches(|c| c == '[' || c == ']').trim();
                if name == header {
                    in_section = want.is_none_or(|w| w == count);
                    count += 1;
                } else {
                    if name == sub && (in_section || want.is_none()) {
                        return no + 1;
                    }
                    in_section = false;
                }
                continue;
            }
            if in_section && t.contains('=') && t.split('=').next().unwrap_or("").trim() == key {
                return no + 1;
            }
        }
    }
    0
}
