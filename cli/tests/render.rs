//! Pictures: the SVG parses, shows three views with every bone, joint and
//! DOF axis, the target, the reachable sphere and the ghosted start pose, in
//! the right places.

mod common;

use armctl::config::ArmConfig;
use armctl::ik::SolverKind;
use armctl::render::{render_svg, Scene};
use glam::DVec3;

fn picture(cfg: &ArmConfig, target: DVec3) -> (String, armctl::ik::Solution) {
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let home = cfg.skeleton.home_angles();
    let sol = common::reach(SolverKind::Improved.build().as_mut(), &chain, target, &home);
    let svg = render_svg(&Scene {
        skeleton: &cfg.skeleton,
        chain: &chain,
        end: &sol.angles,
        start: Some(&home),
        target: Some(target),
        title: "test".into(),
        workspace: None,
    });
    (svg, sol)
}

fn count(view: roxmltree::Node<'_, '_>, tag: &str, class: &str) -> usize {
    view.descendants()
        .filter(|n| n.has_tag_name(tag) && n.attribute("class") == Some(class))
        .count()
}

fn num(n: roxmltree::Node<'_, '_>, attr: &str) -> f64 {
    n.attribute(attr)
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

#[test]
fn three_views_with_everything_in_them() {
    for cfg in [common::arm(), common::humanoid()] {
        let target = if cfg.skeleton.joints().len() > 3 {
            DVec3::new(0.6, -0.1, 0.3)
        } else {
            DVec3::new(0.3, 0.1, 0.25)
        };
        let (svg, _) = picture(&cfg, target);
        let doc = roxmltree::Document::parse(&svg)
            .unwrap_or_else(|e| panic!("the SVG does not parse: {e}"));
        let views: Vec<_> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("view"))
            .collect();
        let ids: Vec<&str> = views.iter().filter_map(|v| v.attribute("id")).collect();
        assert_eq!(ids, vec!["front", "side", "top"]);
        let joints = cfg.skeleton.joints().len();
        for v in &views {
            assert_eq!(count(*v, "line", "bone end"), joints);
            assert_eq!(count(*v, "line", "bone start"), joints);
            assert_eq!(count(*v, "circle", "joint"), joints);
            let axes = v
                .descendants()
                .filter(|n| n.attribute("class").is_some_and(|c| c.starts_with("axis ")))
                .count();
            assert_eq!(axes, cfg.skeleton.dofs().len());
            assert_eq!(count(*v, "circle", "reach"), 1);
            assert_eq!(count(*v, "g", "target"), 1);
        }
    }
}

#[test]
fn the_target_and_the_effector_land_where_they_should() {
    let cfg = common::arm();
    let target = DVec3::new(0.3, 0.1, 0.25);
    let (svg, sol) = picture(&cfg, target);
    assert!(sol.reached);
    let doc = roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{e}"));
    let scale = num(doc.root_element(), "data-scale-px-per-m");
    assert!(scale.is_finite() && scale > 0.0);
    for view in doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("view"))
    {
        let t = view
            .descendants()
            .find(|n| n.attribute("class") == Some("target"))
            .unwrap_or_else(|| panic!("no target"));
        let e = view
            .descendants()
            .find(|n| n.attribute("class") == Some("effector"))
            .unwrap_or_else(|| panic!("no effector"));
        // Reached: the effector's marker sits on the target's (0.1 mm × scale).
        assert!(
            (num(t, "data-x") - num(e, "cx")).abs() < 0.5
                && (num(t, "data-y") - num(e, "cy")).abs() < 0.5
        );
    }
    // From home, the target's mark sits off the effector's by the world
    // offset between them, projected per view at the picture's scale.
    let chain = cfg.chain().unwrap_or_else(|e| panic!("{e}"));
    let home = cfg.skeleton.home_angles();
    let svg = render_svg(&Scene {
        skeleton: &cfg.skeleton,
        chain: &chain,
        end: &home,
        start: None,
        target: Some(target),
        title: String::new(),
        workspace: None,
    });
    let doc = roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{e}"));
    let s = num(doc.root_element(), "data-scale-px-per-m");
    let d = target - cfg.skeleton.forward(&home).tip(cfg.ik.effector);
    // (right, up) of each view in world axes.
    for (view, right, up) in [("front", d.y, d.z), ("side", d.x, d.z), ("top", -d.y, d.x)] {
        let v = doc
            .descendants()
            .find(|n| n.attribute("id") == Some(view))
            .unwrap_or_else(|| panic!("{view}"));
        let t = v
            .descendants()
            .find(|n| n.attribute("class") == Some("target"))
            .unwrap_or_else(|| panic!("no target"));
        let e = v
            .descendants()
            .find(|n| n.attribute("class") == Some("effector"))
            .unwrap_or_else(|| panic!("no effector"));
        let (dx, dy) = (
            num(t, "data-x") - num(e, "cx"),
            num(t, "data-y") - num(e, "cy"),
        );
        assert!(
            (dx - right * s).abs() < 1e-6 && (dy + up * s).abs() < 1e-6,
            "{view}: ({dx}, {dy}) vs ({}, {})",
            right * s,
            -up * s
        );
    }
}

#[test]
fn svg_options_write_pictures_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let file = |n: &str| dir.path().join(n).display().to_string();
    let runs: [(Vec<String>, String); 4] = [
        (
            vec![
                "render".into(),
                "--target".into(),
                "0.3".into(),
                "0.1".into(),
                "0.25".into(),
                "-o".into(),
                file("r.svg"),
            ],
            file("r.svg"),
        ),
        (
            vec![
                "solve".into(),
                "0.3".into(),
                "0.1".into(),
                "0.25".into(),
                "--svg".into(),
                file("s.svg"),
            ],
            file("s.svg"),
        ),
        (
            vec![
                "--dry-run".into(),
                "reach".into(),
                "0.3".into(),
                "0.1".into(),
                "0.25".into(),
                "--svg".into(),
                file("a.svg"),
            ],
            file("a.svg"),
        ),
        (
            vec![
                "--dry-run".into(),
                "pose".into(),
                "elbow_flex=30".into(),
                "--svg".into(),
                file("p.svg"),
            ],
            file("p.svg"),
        ),
    ];
    for (args, path) in runs {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = common::armctl(&a, None);
        assert_eq!(common::code(&out), 0, "{a:?}: {}", common::stderr(&out));
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            roxmltree::Document::parse(&text).is_ok(),
            "{path} is not SVG"
        );
    }
}
