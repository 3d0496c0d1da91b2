//! Keep-out zones: a floor and a box. No pose `solve` returns (or `reach`
//! sends) enters one, over 10,000 random targets; a target inside one is
//! refused naming it; the config rules.

mod common;

use armctl::config::ArmConfig;
use armctl::ik::workload::PoseSampler;
use armctl::skeleton::JointAngles;
use common::{armctl, code, json_lines, stderr};

/// The desk arm with a floor at the table and a cup in front of it.
fn with_zones(dir: &std::path::Path) -> (String, ArmConfig) {
    with_box(dir, "cup", [0.15, -0.05, 0.0], [0.25, 0.05, 0.12])
}

/// The desk arm with a floor at the table and this box.
fn with_box(
    dir: &std::path::Path,
    name: &str,
    min: [f64; 3],
    max: [f64; 3],
) -> (String, ArmConfig) {
    let text = without_its_floor();
    let text = text.replacen(
        "[ik]",
        &format!(
            "[workspace]\nfloor_z_m = 0.0\n\n[[workspace.box]]\nname = \"{name}\"\nmin_m = {min:?}\nmax_m = {max:?}\n\n[ik]"
        ),
        1,
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("{e}"));
    let config = ArmConfig::load(&path).unwrap_or_else(|e| panic!("{e}"));
    (path.display().to_string(), config)
}

/// The desk arm's config with its own `[workspace]` (the table's floor)
/// taken out, so a test can give it zones of its own.
fn without_its_floor() -> String {
    let text = std::fs::read_to_string(common::repo_path("config/arm.toml")).unwrap_or_default();
    let floor = "[workspace]\nfloor_z_m = -0.005\n";
    assert!(text.contains(floor), "config/arm.toml has no floor");
    text.replacen(floor, "", 1)
}

/// The pose a result line's `angles_deg` give.
fn pose_of(config: &ArmConfig, line: &serde_json::Value) -> JointAngles {
    let mut pose = config.skeleton.home_angles();
    for (name, deg) in line["angles_deg"].as_object().into_iter().flatten() {
        let dof = config
            .skeleton
            .find_dof(name)
            .unwrap_or_else(|| panic!("{name}"));
        pose.set(dof, deg.as_f64().unwrap_or(0.0).to_radians());
    }
    pose
}

#[test]
fn no_returned_pose_enters_a_zone_over_ten_thousand_targets() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let (path, config) = with_zones(dir.path());
    let chain = config.chain().unwrap_or_else(|e| panic!("{e}"));
    // Targets the arm's tool point reaches (FK of random in-limit poses),
    // many of them near or in the zones, and some anywhere in a box
    // around the arm.
    let mut sampler = PoseSampler::new(4242);
    let mut input = String::new();
    for i in 0..10_000 {
        let t = if i % 10 == 9 {
            glam::DVec3::new(
                sampler.unit() * 1.2 - 0.6,
                sampler.unit() * 1.2 - 0.6,
                sampler.unit() * 0.8 - 0.1,
            )
        } else {
            let pose = sampler.pose(&config.skeleton, &chain);
            config.ik.effector_m(&config.skeleton.forward(&pose))
        };
        input.push_str(&format!("{} {} {}\n", t.x, t.y, t.z));
    }
    let out = armctl(&["-c", &path, "solve", "-", "--json"], Some(&input));
    assert!(matches!(code(&out), 0 | 4 | 5), "{}", stderr(&out));
    let lines = json_lines(&out);
    assert_eq!(lines.len(), 10_000);
    let targets: Vec<glam::DVec3> = input
        .lines()
        .map(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect();
            glam::DVec3::new(v[0], v[1], v[2])
        })
        .collect();
    let (mut returned, mut in_zone, mut kept_out) = (0, 0, 0);
    for (line, target) in lines.iter().zip(&targets) {
        if line.get("error").is_some() {
            // Refused: the target lies in a zone, or every answer entered one.
            if config.workspace.zone_of(*target).is_some() {
                in_zone += 1;
            } else {
                kept_out += 1;
                assert!(
                    line["error"]
                        .as_str()
                        .is_some_and(|e| e.contains("keep-out")),
                    "{line}"
                );
            }
            continue;
        }
        returned += 1;
        let pose = pose_of(&config, line);
        assert!(pose.check(&config.skeleton).is_ok(), "a limit broken");
        if let Some(intrusion) = config.intrusion(&pose) {
            panic!("line {}: {intrusion}", line["line"]);
        }
    }
    // Every target outside the zones but a few got an answer outside them.
    let outside = returned + kept_out;
    assert!(in_zone > 0, "some targets lie in the zones");
    assert!(
        kept_out * 50 <= outside,
        "{kept_out} of {outside} targets outside the zones got no answer"
    );
}

#[test]
fn a_target_in_a_zone_is_refused_naming_it_and_nothing_is_sent() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let (path, _) = with_zones(dir.path());
    for (target, zone) in [
        (["0.2", "0", "0.05"], "box `cup`"),
        (["0.3", "0", "-0.05"], "the floor"),
    ] {
        for command in ["solve", "reach"] {
            let mut args = vec!["-c", path.as_str(), "--dry-run", command];
            args.extend_from_slice(&target);
            let out = armctl(&args, None);
            assert_eq!(code(&out), 5, "{command} {target:?}: {}", stderr(&out));
            assert!(stderr(&out).contains(zone), "{}", stderr(&out));
        }
    }
    // A straight line through a wall is refused before anything moves.
    let (wall, _) = with_box(dir.path(), "wall", [0.26, -0.2, 0.0], [0.32, 0.2, 0.25]);
    let out = common::armctl_line(
        &format!("-c {wall} --dry-run reach 0.35 0 0.1 --linear --duration 0.3 --json"),
        None,
    );
    assert_eq!(code(&out), 4, "{}", stderr(&out));
    assert!(stderr(&out).contains("keep-out zone"), "{}", stderr(&out));
}

#[test]
fn the_workspace_rules() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let base = without_its_floor();
    for (zones, key, rule) in [
        (
            "[workspace]\nfloor_z_m = 0.5\n",
            "workspace.floor_z_m",
            "above the arm's base",
        ),
        (
            "[workspace]\nfloor_z_m = nan\n",
            "workspace.floor_z_m",
            "finite",
        ),
        (
            "[[workspace.box]]\nmin_m = [0, 0, 0]\nmax_m = [0.1, 0, 0.1]\n",
            "workspace.box[0].max_m",
            "above min_m",
        ),
    ] {
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, base.replacen("[ik]", &format!("{zones}\n[ik]"), 1))
            .unwrap_or_else(|e| panic!("{e}"));
        let err = ArmConfig::load(&path)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(err.contains(key) && err.contains(rule), "{err}");
        assert!(err.contains("bad.toml:"), "file:line: {err}");
    }
}

#[test]
fn render_draws_the_floor_and_the_boxes() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let (path, _) = with_zones(dir.path());
    let out = armctl(
        &["-c", &path, "render", "--target", "0.3", "0.1", "0.25"],
        None,
    );
    assert_eq!(code(&out), 0, "{}", stderr(&out));
    let svg = common::stdout(&out);
    let doc = roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{e}"));
    let count = |class: &str| {
        doc.descendants()
            .filter(|n| n.attribute("class") == Some(class))
            .count()
    };
    assert_eq!(count("floor"), 2, "a line in the front and side views");
    assert_eq!(count("keepout"), 3, "the cup in every view");
    assert!(svg.contains("data-zone=\"cup\""));
}
