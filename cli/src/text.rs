//! Echoing what a user gave in a message, safely: control characters (a NUL
//! byte, an escape sequence that would repaint the terminal) are escaped, and
//! a long value is cut, so a 1 MB argument gives a one-line error.

pub(crate) use armctl::text::quoted;
