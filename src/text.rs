//! How values appear in messages: a value echoed back inside backquotes,
//! degrees without trailing zeros. The library's errors and the command
//! line's read alike through these.

/// Characters of a value kept in a message.
const MAX_ECHO_CHARS: usize = 40;

/// `value` as it may appear inside backquotes in a message: control
/// characters and backquotes escaped, cut after 40 characters (a value
/// pasted by mistake does not flood the terminal).
pub fn quoted(value: &str) -> String {
    let mut out = String::new();
    for (shown, c) in value.chars().enumerate() {
        if shown == MAX_ECHO_CHARS {
            out.push_str(&format!("… ({} bytes in all)", value.len()));
            return out;
        }
        if c.is_control() || c == '`' {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// Degrees for messages: three decimals at most, no trailing zeros, never
/// `-0`.
pub fn degrees(angle_deg: f64) -> String {
    let s = format!("{angle_deg:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn control_characters_are_escaped_and_long_values_cut() {
        assert_eq!(quoted("elbow"), "elbow");
        assert_eq!(quoted("a\0b\x1b[2J"), "a\\u{0}b\\u{1b}[2J");
        let long = "x".repeat(1_000_000);
        let q = quoted(&long);
        assert!(q.len() < 80, "{q}");
        assert!(q.ends_with("(1000000 bytes in all)"));
    }

    #[test]
    fn degrees_print_without_trailing_zeros() {
        assert_eq!(degrees(150.0), "150");
        assert_eq!(degrees(-0.0001), "0");
        assert_eq!(degrees(12.5), "12.5");
    }
}
