//! Bad input is refused before anything is sent, or skipped as one bad
//! line: timeouts, output paths, bytes that are not UTF-8, options that do
//! not fit a stream, duplicate keys, huge or unprintable values.

mod common;

use common::{armctl, code, json_lines, one_json, slow_arm, stderr, stdout};

/// Whether anything went on the bus: `--trace` prints every packet.
fn sent_anything(out: &std::process::Output) -> bool {
    stderr(out).contains("sending")
}

#[test]
fn a_timeout_is_checked_before_anything_is_sent() {
    for bad in ["inf", "1e300", "-1", "nan", "0"] {
        for cmd in [
            vec!["reach", "0.25", "0.1", "0.2", "--wait", "--timeout", bad],
            vec!["pose", "--home", "--wait", "--timeout", bad],
        ] {
            let mut args = vec!["--dry-run", "--trace"];
            args.extend(cmd);
            let out = armctl(&args, None);
            assert_eq!(code(&out), 5, "--timeout {bad}: {}", stderr(&out));
            assert!(
                stderr(&out).contains("--timeout must be"),
                "{}",
                stderr(&out)
            );
            assert!(
                !sent_anything(&out),
                "--timeout {bad} sent: {}",
                stderr(&out)
            );
        }
    }
}

#[test]
fn a_timeout_without_wait_is_refused_not_ignored() {
    for cmd in [
        vec!["reach", "0.25", "0.1", "0.2", "--timeout", "3"],
        vec!["pose", "--home", "--timeout", "3"],
        vec![
            "-c",
            "config/open_manipulator_x.toml",
            "grip",
            "close",
            "--timeout",
            "3",
        ],
    ] {
        let mut args = vec!["--dry-run", "--trace"];
        args.extend(cmd.iter().copied());
        let out = armctl(&args, None);
        assert_eq!(code(&out), 5, "{cmd:?}: {}", stderr(&out));
        assert!(
            stderr(&out).contains("add --wait or leave --timeout out"),
            "{}",
            stderr(&out)
        );
        assert!(!sent_anything(&out), "{cmd:?} sent: {}", stderr(&out));
    }
}

#[test]
fn a_wait_that_times_out_is_not_success() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let slow = slow_arm(dir.path()).display().to_string();
    let out = common::armctl_line(
        &format!("-c {slow} --dry-run reach 0.25 0.1 0.2 --wait --timeout 0.3 --json"),
        None,
    );
    assert_eq!(code(&out), 10, "{}", stderr(&out));
    let v = one_json(&out);
    assert_eq!(v["wait"]["outcome"], "timed out");
    assert_eq!(v["reached"], false, "the measured result: {v}");
    assert!(v["wait"]["measured_error_mm"].as_f64().unwrap_or(0.0) > 5.0);
    assert!(
        stderr(&out).contains("had not arrived after 0.3 s; the arm decelerated to rest in"),
        "{}",
        stderr(&out)
    );
    let out = common::armctl_line(
        &format!("-c {slow} --dry-run pose elbow_flex=60 --wait --timeout 0.3"),
        None,
    );
    assert_eq!(code(&out), 10, "{}", stderr(&out));
}

#[test]
fn an_unwritable_svg_path_is_refused_before_the_arm_moves() {
    for cmd in [
        vec!["reach", "0.25", "0.1", "0.2"],
        vec!["point", "2", "0.5", "1"],
        vec!["pose", "--home"],
    ] {
        let mut args = vec!["--dry-run", "--trace"];
        args.extend(cmd);
        args.extend(["--svg", "/nonexistent-dir/x.svg"]);
        let out = armctl(&args, None);
        assert_eq!(code(&out), 5, "{}", stderr(&out));
        assert!(
            stderr(&out).contains("--svg /nonexistent-dir/x.svg: cannot write there"),
            "{}",
            stderr(&out)
        );
        assert!(!sent_anything(&out), "{}", stderr(&out));
    }
}

#[test]
fn wait_and_svg_are_refused_on_a_stream() {
    for extra in [vec!["--wait"], vec!["--svg", "x.svg"]] {
        let mut args = vec!["--dry-run", "--trace", "reach", "-"];
        args.extend(extra);
        let out = armctl(&args, Some("0.3 0 0.2\n"));
        assert_eq!(code(&out), 5, "{}", stderr(&out));
        assert!(
            stderr(&out).contains("are for one target"),
            "{}",
            stderr(&out)
        );
        assert!(!sent_anything(&out));
    }
}

#[test]
fn bytes_that_are_not_utf8_are_one_bad_line() {
    // A lone 0xFF byte cannot be put in a &str: the bytes by hand.
    let mut bytes = b"0.3 0 0.2\n\xff\xfe\n0.3 0.02 0.2\n".to_vec();
    for cmd in [
        vec!["solve", "-", "--json"],
        vec!["--dry-run", "reach", "-", "--json"],
        vec!["--dry-run", "point", "-", "--json"],
    ] {
        let out = common::armctl_bytes(&cmd, &bytes);
        assert_eq!(code(&out), 5, "{cmd:?}: {}", stderr(&out));
        let lines = json_lines(&out);
        assert_eq!(lines.len(), 3, "{cmd:?}: {}", stdout(&out));
        assert_eq!(lines[1]["line"], 2);
        assert!(lines[1]["error"]
            .as_str()
            .is_some_and(|e| e.contains("not UTF-8")));
        assert_eq!(lines[2]["line"], 3, "the stream went on");
        assert!(
            stderr(&out).contains("line 2: not UTF-8"),
            "{}",
            stderr(&out)
        );
    }
    bytes = b"{\"elbow_flex\": 10}\n\xff\n# a comment\n{\"elbow_flex\": 20}\n".to_vec();
    let out = common::armctl_bytes(&["fk", "-", "--json"], &bytes);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    let lines = json_lines(&out);
    assert_eq!(lines.len(), 3, "the comment is skipped: {}", stdout(&out));
    assert_eq!(lines[2]["line"], 4);
}

#[test]
fn fk_refuses_a_dof_given_twice() {
    let out = armctl(
        &["fk", "-", "--json"],
        Some("{\"elbow_flex\": 10, \"elbow_flex\": 20}\n{\"elbow_flex\": 20}\n"),
    );
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    let lines = json_lines(&out);
    assert!(lines[0]["error"]
        .as_str()
        .is_some_and(|e| e.contains("`elbow_flex` is given twice")));
    assert_eq!(lines[1]["line"], 2);
}

#[test]
fn huge_and_unprintable_values_are_cut_and_escaped_in_messages() {
    // One argument may be 128 KiB at most (Linux): 100 kB of it.
    let huge = "9".repeat(100_000) + "x";
    let out = armctl(&["fk", &format!("elbow_flex={huge}")], None);
    assert_eq!(code(&out), 5);
    let err = stderr(&out);
    assert!(err.len() < 300, "{} bytes of message", err.len());
    assert!(err.contains("bytes in all"), "{err}");
    // On stdin, a 60 kB value in a line, and a 1 MB line.
    let line = format!("{{\"elbow_flex\": \"{}\"}}\n", "y".repeat(60_000));
    let mega = "z".repeat(1_000_000) + "\n";
    let out = armctl(&["fk", "-"], Some(&format!("{line}{mega}")));
    assert_eq!(code(&out), 5);
    let err = stderr(&out);
    assert!(err.len() < 400, "{} bytes of message: {err}", err.len());
    assert!(err.contains("line 2: longer than 65536 bytes"), "{err}");
    let out = armctl(&["fk", "-"], Some("{\"elb\\u0000ow\": 1}\n"));
    let err = stderr(&out);
    assert!(!err.contains('\0'), "a raw NUL reached the terminal");
    assert!(err.contains("elb\\u{0}ow"), "{err}");
    let out = armctl(&["solve", "1", "2", "\u{1b}[2Jx"], None);
    assert_eq!(code(&out), 5);
    assert!(!stderr(&out).contains('\u{1b}'), "{}", stderr(&out));
}

#[test]
fn a_baud_is_read_once_and_given_to_each_command_as_it_takes_it() {
    // A rate no servo family has: exit 5, before the bus opens.
    let out = armctl(&["--dry-run", "--baud", "12345", "status"], None);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("`12345` is not a servo baud rate (Dynamixel: 9600, 57600"),
        "{}",
        stderr(&out)
    );
    // Feetech's 500,000 on the default arm's Dynamixel bus: exit 5 too.
    let out = armctl(&["--dry-run", "--baud", "500000", "status"], None);
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("500000 is not a rate of the dynamixel servos"),
        "{}",
        stderr(&out)
    );
    // A list is for scan and setup; status takes one.
    let out = armctl(&["--dry-run", "--baud", "57600,1000000", "status"], None);
    assert_eq!(code(&out), 5);
    assert!(stderr(&out).contains("`status` takes one baud rate"));
    // Scan takes the list (the dry-run chain answers at the config's baud).
    let out = armctl(
        &["--dry-run", "--baud", "57600,1000000", "scan", "--json"],
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
}

#[test]
fn a_target_in_millimetres_is_refused_and_nothing_moves() {
    for cmd in [
        vec!["reach", "250", "100", "200"],
        vec!["reach", "250", "100", "200", "--linear"],
        vec!["solve", "250", "100", "200"],
        vec!["point", "1e6", "0", "0"],
    ] {
        let mut args = vec!["--dry-run", "--trace"];
        args.extend(cmd.iter().copied());
        let out = armctl(&args, None);
        assert_eq!(code(&out), 5, "{cmd:?}: {}", stderr(&out));
        assert!(stderr(&out).contains("the arm reaches"), "{}", stderr(&out));
        assert!(!sent_anything(&out), "{cmd:?} sent: {}", stderr(&out));
    }
    let out = armctl(&["--dry-run", "reach", "250", "100", "200"], None);
    assert!(
        stderr(&out).contains("Are the numbers millimetres? In metres that is 0.25 0.1 0.2"),
        "{}",
        stderr(&out)
    );
    // Aiming at a far point is what `point` is for.
    let out = armctl(&["--dry-run", "point", "250", "100", "200"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    // In a stream, the far line is skipped and the others are sent.
    let out = armctl(
        &["--dry-run", "--json", "reach", "-"],
        Some("0.25 0.1 0.2\n250 100 200\n0.25 0.1 0.21\n"),
    );
    assert_eq!(code(&out), 5, "{}", stderr(&out));
    assert!(
        stderr(&out).contains("line 2: the target"),
        "{}",
        stderr(&out)
    );
    let reached = json_lines(&out)
        .iter()
        .filter(|v| v["reached"].as_bool() == Some(true))
        .count();
    assert_eq!(reached, 2, "{}", stdout(&out));
}

#[test]
fn a_stream_refuses_svg_as_reach_does() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let svg = dir.path().join("s.svg").display().to_string();
    for cmd in ["solve", "reach"] {
        let mut args = vec!["--dry-run", cmd, "-", "--svg", &svg];
        if cmd == "solve" {
            args.remove(0);
        }
        let out = armctl(&args, Some("0.25 0.1 0.2\n"));
        assert_eq!(code(&out), 5, "{cmd}: {}", stderr(&out));
        assert!(stderr(&out).contains("--svg"), "{}", stderr(&out));
        assert!(!std::path::Path::new(&svg).exists());
    }
}

#[test]
fn a_config_that_is_not_there_says_where_it_was_looked_for() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let out = common::command()
        .arg("check")
        .current_dir(dir.path())
        .output()
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(out.status.code(), Some(3));
    let err = String::from_utf8_lossy(&out.stderr);
    let here = dir
        .path()
        .canonicalize()
        .unwrap_or_else(|e| panic!("{e}"))
        .display()
        .to_string();
    assert!(err.contains("config/arm.toml: cannot read"), "{err}");
    assert!(err.contains(&here) && err.contains("-c"), "{err}");
}
