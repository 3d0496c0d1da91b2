//! A zenoh session of the tests' own, a peer of `armctl serve`'s: what an
//! rmw_zenoh node would open to reach it (shared by the serve test and
//! the serve benchmark).

use zenoh::{Config, Wait};

/// A peer session connected to the node listening on `port` of loopback:
/// no listening of its own, no multicast scouting.
pub fn zenoh_peer(port: u16) -> zenoh::Session {
    let mut c = Config::default();
    for (k, v) in [
        ("mode", r#""peer""#.to_string()),
        ("connect/endpoints", format!(r#"["tcp/127.0.0.1:{port}"]"#)),
        ("listen/endpoints", "[]".to_string()),
        ("scouting/multicast/enabled", "false".to_string()),
    ] {
        c.insert_json5(k, &v).unwrap_or_else(|e| panic!("{k}: {e}"));
    }
    zenoh::open(c).wait().unwrap_or_else(|e| panic!("{e}"))
}
