//! The zenoh session `serve` opens: rmw_zenoh's defaults, or zenoh's own
//! JSON5 file, then the endpoints the command line gives, each checked here
//! so that a typo is refused before the arm is touched.

use crate::NodeError;
use std::path::Path;

/// rmw_zenoh's session defaults: peer mode, a router at
/// tcp/localhost:7447, listening on the loopback, gossip on, multicast
/// scouting off.
const DEFAULTS: [(&str, &str); 5] = [
    ("mode", r#""peer""#),
    ("connect/endpoints", r#"["tcp/localhost:7447"]"#),
    ("listen/endpoints", r#"["tcp/localhost:0"]"#),
    ("scouting/multicast/enabled", "false"),
    ("scouting/gossip/enabled", "true"),
];

/// The configuration: `file`'s (else rmw_zenoh's defaults, `DEFAULTS`), then `connect` and
/// `listen`, each replacing its list where given.
pub fn config(
    file: Option<&Path>,
    connect: &[String],
    listen: &[String],
) -> Result<zenoh::Config, NodeError> {
    let mut c = match file {
        Some(path) => {
            let what = format!("--zenoh-config {}", path.display());
            let text = std::fs::read_to_string(path)
                .map_err(|e| NodeError::BadInput(format!("{what}: {e}; nothing was sent")))?;
            zenoh::Config::from_json5(&text).map_err(|e| {
                NodeError::BadInput(format!("{what}: {}; nothing was sent", text_of(&e)))
            })?
        }
        None => {
            let mut c = zenoh::Config::default();
            for (key, value) in DEFAULTS {
                c.insert_json5(key, value).map_err(|e| {
                    NodeError::BadInput(format!("zenoh's {key}: {}; nothing was sent", text_of(&e)))
                })?;
            }
            c
        }
    };
    for (key, given, flag, may_be_any_port) in [
        ("connect/endpoints", connect, "--connect", false),
        ("listen/endpoints", listen, "--listen", true),
    ] {
        if given.is_empty() {
            continue;
        }
        for e in given {
            check_endpoint(e, may_be_any_port).map_err(|why| {
                NodeError::BadInput(format!("{flag} `{e}`: {why}; nothing was sent"))
            })?;
        }
        let list = serde_json::to_string(given)
            .map_err(|e| NodeError::BadInput(format!("{flag}: {e}; nothing was sent")))?;
        c.insert_json5(key, &list).map_err(|e| {
            NodeError::BadInput(format!("{flag}: {}; nothing was sent", text_of(&e)))
        })?;
    }
    Ok(c)
}

/// An endpoint this build can use: `tcp/HOST:PORT` (zenoh's `?metadata`
/// and `#config` suffixes allowed), port 1-65535, or 0 (any) where
/// `may_be_any_port`.
fn check_endpoint(endpoint: &str, may_be_any_port: bool) -> Result<(), String> {
    let Some((protocol, rest)) = endpoint.split_once('/') else {
        return Err("an endpoint is PROTOCOL/ADDRESS, e.g. tcp/192.168.1.5:7447".into());
    };
    if protocol != "tcp" {
        return Err(format!(
            "`{protocol}` is not a transport armctl has (TCP only, as rmw_zenoh's defaults)"
        ));
    }
    let address = rest.split(['?', '#']).next().unwrap_or_default();
    let Some((host, port)) = address.rsplit_once(':') else {
        return Err("a TCP endpoint is tcp/HOST:PORT".into());
    };
    let host = host.trim_start_matches('[').trim_end_matches(']');
    if host.is_empty() || host.contains(char::is_whitespace) {
        return Err(format!("`{host}` is not a host name or address"));
    }
    match port.parse::<u16>() {
        Ok(0) if !may_be_any_port => Err("port 0 is only for --listen (any free port)".into()),
        Ok(_) => Ok(()),
        Err(_) => Err(format!("`{port}` is not a port (1-65535)")),
    }
}

/// A zenoh error as text for a user: without the source file and line
/// zenoh appends to each message (` at …/src/lib.rs:183.`).
pub(crate) fn text_of(e: &dyn std::fmt::Display) -> String {
    let mut text = e.to_string();
    while let Some(cut) = source_location(&text) {
        text.replace_range(cut, "");
    }
    text.trim().to_string()
}

/// Where ` at PATH.rs:LINE.` is in `text` (what follows it, such as a
/// closing bracket, stays).
fn source_location(text: &str) -> Option<std::ops::Range<usize>> {
    let mut from = 0;
    while let Some(i) = text[from..].find(" at ") {
        let start = from + i;
        let word_start = start + 4;
        let rest = &text[word_start..];
        let word = &rest[..rest.find(char::is_whitespace).unwrap_or(rest.len())];
        if let Some(rs) = word.find(".rs:").filter(|&rs| rs > 0) {
            let after = &word[rs + 4..];
            let digits = after.bytes().take_while(u8::is_ascii_digit).count();
            if digits > 0 {
                let dot = usize::from(after[digits..].starts_with('.'));
                return Some(start..word_start + rs + 4 + digits + dot);
            }
        }
        from = word_start;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn endpoints_are_checked_before_zenoh_sees_them() {
        for good in [
            "tcp/127.0.0.1:7447",
            "tcp/localhost:7447",
            "tcp/[::1]:7447",
            "tcp/192.168.1.5:7447#iface=eth0",
        ] {
            assert_eq!(check_endpoint(good, false), Ok(()), "{good}");
        }
        assert_eq!(check_endpoint("tcp/0.0.0.0:0", true), Ok(()));
        for (bad, says) in [
            ("bogus", "PROTOCOL/ADDRESS"),
            ("udp/127.0.0.1:7447", "TCP only"),
            ("quic/127.0.0.1:7447", "TCP only"),
            ("tcp/127.0.0.1", "tcp/HOST:PORT"),
            ("tcp/:7447", "host"),
            ("tcp/127.0.0.1:99999", "not a port"),
            ("tcp/127.0.0.1:x", "not a port"),
            ("tcp/127.0.0.1:0", "only for --listen"),
        ] {
            let why = check_endpoint(bad, false).err().unwrap_or_default();
            assert!(why.contains(says), "{bad}: {why}");
        }
    }

    #[test]
    fn zenoh_source_locations_are_cut() {
        assert_eq!(
            text_of(&"Unicast not supported for udp protocol at /root/.cargo/registry/src/x/zenoh-link-1.10.2/src/lib.rs:183."),
            "Unicast not supported for udp protocol"
        );
        assert_eq!(
            text_of(&"bad at /a/b.rs:1. - Caused by worse at /c/d.rs:22."),
            "bad - Caused by worse"
        );
        assert_eq!(
            text_of(&"[127.0.0.1:17600: Address already in use (os error 98) at /r/tcp.rs:61.]"),
            "[127.0.0.1:17600: Address already in use (os error 98)]"
        );
        // Text that only looks a little like one stays.
        assert_eq!(text_of(&"look at this.rs: now"), "look at this.rs: now");
    }

    #[test]
    fn a_flag_replaces_the_default_endpoints() {
        let c = config(None, &["tcp/10.0.0.2:7447".into()], &[]).unwrap_or_else(|e| panic!("{e}"));
        let connect = c.get_json("connect/endpoints").unwrap_or_default();
        assert!(connect.contains("tcp/10.0.0.2:7447"), "{connect}");
        assert!(!connect.contains("localhost"), "{connect}");
        let listen = c.get_json("listen/endpoints").unwrap_or_default();
        assert!(listen.contains("tcp/localhost:0"), "{listen}");
        let bad = config(None, &[], &["udp/0.0.0.0:7000".into()]).err();
        assert!(bad.is_some_and(|e| e.to_string().contains("--listen `udp/0.0.0.0:7000`")));
    }
}
