//! Other descriptions of an arm, made into armctl configs: a URDF's chain
//! ([`urdf`]), written out as a commented config ([`config_text`]).

pub mod urdf;

mod toml_text;

pub use toml_text::config_text;

/// Why a description could not be imported. Nothing is written then.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// The file is not well-formed URDF XML.
    #[error("not a readable URDF: {message}")]
    Xml {
        /// The parser's words (with its line and column where it gives them).
        message: String,
    },
    /// A joint names a link the file does not have.
    #[error("{}joint `{joint}` names link `{link}`, which the file does not have", at_line(*.line))]
    MissingLink {
        /// The joint.
        joint: String,
        /// The link it names.
        link: String,
        /// The joint's line.
        line: Option<usize>,
    },
    /// The links do not form a tree.
    #[error("{}the links form a loop at `{link}`: {detail}", at_line(*.line))]
    Loop {
        /// A link on the loop.
        link: String,
        /// How.
        detail: String,
        /// Its line.
        line: Option<usize>,
    },
    /// `--base` or `--tip` names no link.
    #[error("{option} {link}: the file has no link of that name")]
    NoSuchLink {
        /// The link asked for.
        link: String,
        /// The option that asked.
        option: &'static str,
    },
    /// The tip does not hang below the base.
    #[error("link `{tip}` does not hang below `{base}`")]
    NotBelow {
        /// The tip.
        tip: String,
        /// The base.
        base: String,
    },
    /// More than one link could be the base or the tip.
    #[error("which {what}? give --{what} LINK; the candidates: {}", .candidates.join(", "))]
    Ambiguous {
        /// `base` or `tip`.
        what: &'static str,
        /// The links it could be.
        candidates: Vec<String>,
    },
    /// A joint on the chain cannot be a skeleton joint.
    #[error("{}joint `{joint}`: {rule}", at_line(*.line))]
    Refused {
        /// The joint.
        joint: String,
        /// Why not.
        rule: String,
        /// Its line.
        line: Option<usize>,
    },
    /// No revolute or continuous joint between base and tip.
    #[error("no revolute or continuous joint between `{base}` and `{tip}`: nothing to turn")]
    NothingToTurn {
        /// The base.
        base: String,
        /// The tip.
        tip: String,
    },
}

fn at_line(line: Option<usize>) -> String {
    line.map_or_else(String::new, |l| format!("line {l}: "))
}
