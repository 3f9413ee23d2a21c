//! `serve --tiles URL-TEMPLATE`: an operator's own tile server for the
//! page's map. Checked at start: `http://` or `https://`, `{z}`, `{x}` and
//! `{y}` in it, a plain host name (optionally `{s}.` in front); from it the
//! origin the page's Content-Security-Policy allows images from (the only
//! origin besides the service's own).

/// A checked tile template and the CSP source it needs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Tiles {
    /// The template as given (`https://{s}.tiles.example/{z}/{x}/{y}.png`).
    pub template: String,
    /// Its origin as a CSP host source (`https://*.tiles.example`).
    pub csp_source: String,
}

/// The longest template accepted, bytes.
pub const MAX_LEN: usize = 512;

/// Checks a `--tiles` template; the error says what is wrong with it.
pub fn parse(template: &str) -> Result<Tiles, String> {
    let bad = |why: &str| Err(format!("--tiles {template:?}: {why}"));
    if template.len() > MAX_LEN {
        return bad("longer than 512 bytes");
    }
    let Some((scheme, rest)) = template.split_once("://") else {
        return bad("not an http:// or https:// URL");
    };
    if scheme != "http" && scheme != "https" {
        return bad("not an http:// or https:// URL");
    }
    for p in ["{z}", "{x}", "{y}"] {
        if !template.contains(p) {
            return bad("needs {z}, {x} and {y}");
        }
    }
    if template
        .chars()
        .any(|c| c.is_control() || c.is_whitespace() || matches!(c, '"' | '\'' | ';' | '<' | '>'))
    {
        return bad("contains a space, quote, ';', '<', '>' or control character");
    }
    let authority = rest.split('/').next().unwrap_or("");
    let (host, wildcard) = match authority.strip_prefix("{s}.") {
        Some(h) => (h, true),
        None => (authority, false),
    };
    let plain = |c: char| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | ':' | '[' | ']');
    if host.is_empty() || !host.chars().all(plain) {
        return bad("the host must be a plain name or address (optionally {s}. in front)");
    }
    let star = if wildcard { "*." } else { "" };
    Ok(Tiles {
        template: template.to_string(),
        csp_source: format!("{scheme}://{star}{host}"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn templates_and_their_csp_sources() {
        let t = parse("https://{s}.tile.example.org/{z}/{x}/{y}.png").unwrap();
        assert_eq!(t.csp_source, "https://*.tile.example.org");
        let t = parse("http://127.0.0.1:8081/tiles/{z}/{x}/{y}.png").unwrap();
        assert_eq!(t.csp_source, "http://127.0.0.1:8081");
        assert!(parse("ftp://a/{z}/{x}/{y}").is_err());
        assert!(parse("https://a/{z}/{x}.png").is_err());
        assert!(parse("https://a b/{z}/{x}/{y}").is_err());
        assert!(parse("https://a;script-src */{z}/{x}/{y}").is_err());
        assert!(parse("https://{z}.a/{z}/{x}/{y}").is_err());
        assert!(parse("//a/{z}/{x}/{y}").is_err());
        assert!(parse(&format!("https://a/{}{{z}}{{x}}{{y}}", "x".repeat(600))).is_err());
    }
}
