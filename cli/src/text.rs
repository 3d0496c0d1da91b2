//! Echoing what a user gave in a message, safely: control characters (a NUL
//! byte, an escape sequence that would repaint the terminal) are escaped, and
//! a long value is cut, so a 1 MB argument gives a one-line error.

/// Characters of a value kept in a message.
const MAX_ECHO_CHARS: usize = 40;

/// `value` as it may appear inside backquotes in a message.
pub(crate) fn quoted(value: &str) -> String {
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
}
