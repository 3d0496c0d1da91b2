//! `armctl import urdf` on the makers' URDFs in `../shared/robots/`: the
//! config's forward kinematics equals the URDF's own at random joint
//! values (the URDF read here with roxmltree and composed by hand, not by
//! the importer's code), every refusal rule, and the round trip through
//! `export urdf`.

mod common;

use armctl::config::ArmConfig;
use common::{armctl, code, stderr};
use glam::{DQuat, DVec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The makers' URDFs, as `tests/robots/README.md` says where from.
fn robots() -> PathBuf {
    common::repo().join("tests/robots")
}

fn attr<'a>(n: Option<roxmltree::Node<'a, 'a>>, a: &str) -> Option<&'a str> {
    n.and_then(|n| n.attribute(a))
}

/// One URDF joint as the file says it.
struct UrdfJoint {
    name: String,
    kind: String,
    parent: String,
    child: String,
    xyz: DVec3,
    rpy: [f64; 3],
    axis: DVec3,
    lower: f64,
    upper: f64,
}

fn triple(s: Option<&str>, default: [f64; 3]) -> [f64; 3] {
    let Some(s) = s else { return default };
    let v: Vec<f64> = s
        .split_whitespace()
        .map(|x| x.parse().unwrap_or_else(|e| panic!("{x}: {e}")))
        .collect();
    [v[0], v[1], v[2]]
}

fn read_joints(path: &Path) -> Vec<UrdfJoint> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{e}"));
    let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{e}"));
    doc.root_element()
        .children()
        .filter(|n| n.has_tag_name("joint"))
        .map(|j| {
            let child = |tag: &str| j.children().find(|c| c.has_tag_name(tag));
            let origin = child("origin");
            let limit = child("limit");
            UrdfJoint {
                name: j.attribute("name").unwrap_or_default().to_string(),
                kind: j.attribute("type").unwrap_or_default().to_string(),
                parent: attr(child("parent"), "link")
                    .unwrap_or_default()
                    .to_string(),
                child: attr(child("child"), "link").unwrap_or_default().to_string(),
                xyz: DVec3::from_array(triple(attr(origin, "xyz"), [0.0; 3])),
                rpy: triple(attr(origin, "rpy"), [0.0; 3]),
                axis: DVec3::from_array(triple(attr(child("axis"), "xyz"), [1.0, 0.0, 0.0]))
                    .normalize(),
                lower: attr(limit, "lower")
                    .map_or(-std::f64::consts::PI, |v| v.parse().unwrap_or(0.0)),
                upper: attr(limit, "upper")
                    .map_or(std::f64::consts::PI, |v| v.parse().unwrap_or(0.0)),
            }
        })
        .collect()
}

/// The world frame (position, rotation) of `link` with the joints at `q`,
/// composed as the URDF spec says: origin (xyz, then rpy about fixed x, y,
/// z), then the joint's rotation about its axis.
fn urdf_frame(joints: &[UrdfJoint], link: &str, q: &HashMap<&str, f64>) -> (DVec3, DQuat) {
    let by_child: HashMap<&str, &UrdfJoint> =
        joints.iter().map(|j| (j.child.as_str(), j)).collect();
    let mut path = Vec::new();
    let mut at = link;
    while let Some(j) = by_child.get(at) {
        path.push(*j);
        at = &j.parent;
    }
    let (mut pos, mut rot) = (DVec3::ZERO, DQuat::IDENTITY);
    for j in path.iter().rev() {
        let [r, p, y] = j.rpy;
        let origin =
            DQuat::from_rotation_z(y) * DQuat::from_rotation_y(p) * DQuat::from_rotation_x(r);
        pos += rot * j.xyz;
        rot *= origin;
        if j.kind == "revolute" || j.kind == "continuous" {
            rot *= DQuat::from_axis_angle(j.axis, q.get(j.name.as_str()).copied().unwrap_or(0.0));
        }
    }
    (pos, rot.normalize())
}

/// Imports `file` with `args`, into a temporary config; its exit code,
/// stderr, and the config when it was written.
fn import(file: &Path, args: &[&str]) -> (i32, String, Option<ArmConfig>, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let out = dir.path().join("imported.toml");
    let mut all = vec!["import", "urdf"];
    let file = file.display().to_string();
    all.push(&file);
    all.extend_from_slice(args);
    let o = out.display().to_string();
    all.extend_from_slice(&["-o", &o]);
    let run = armctl(&all, None);
    let config = out
        .exists()
        .then(|| ArmConfig::load(&out).unwrap_or_else(|e| panic!("{e}")));
    (code(&run), stderr(&run), config, dir)
}

/// A small deterministic generator of joint values.
struct Lcg(u64);

impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn fk_matches(file: &str, tip: &str, samples: usize) {
    let path = robots().join(file);
    let (status, err, config, _dir) = import(&path, &["--tip", tip]);
    assert_eq!(status, 0, "{err}");
    let config = config.unwrap_or_else(|| panic!("nothing written"));
    same_fk(&config, &path, tip, samples);
}

/// The config's tool frame equals the URDF's `tip` link frame at random
/// joint values (and, every tenth pose, beyond the limits).
fn same_fk(config: &ArmConfig, path: &Path, tip: &str, samples: usize) {
    let file = path.display();
    let joints = read_joints(path);
    let sk = &config.skeleton;
    let mut rng = Lcg(7);
    let mut worst = (0.0f64, 0.0f64);
    for n in 0..samples {
        let mut pose = sk.home_angles();
        let mut q = HashMap::new();
        for (i, d) in sk.dofs().iter().enumerate() {
            let u = joints
                .iter()
                .find(|j| j.name == d.name)
                .unwrap_or_else(|| panic!("{}", d.name));
            // The URDF's range, and (every tenth pose) beyond it: the
            // kinematics must agree at any joint value.
            let a = if n % 10 == 9 {
                (rng.unit() - 0.5) * 4.0 * std::f64::consts::PI
            } else {
                u.lower + (u.upper - u.lower) * rng.unit()
            };
            pose.set(armctl::skeleton::DofId(i), a);
            q.insert(u.name.as_str(), a);
        }
        let ours = config.ik.effector_frame(&sk.forward(&pose));
        let (pos, rot) = urdf_frame(&joints, tip, &q);
        let dp = (ours.position_m - pos).length();
        // The angle of the rotation between them (robust where the two
        // are equal to the last bit).
        let dr = (2.0 * (ours.rotation.inverse() * rot).xyz().length().asin()).to_degrees();
        worst = (worst.0.max(dp), worst.1.max(dr));
        assert!(dp < 1e-6, "{file} pose {n}: position off by {dp} m");
        assert!(dr < 1e-4, "{file} pose {n}: orientation off by {dr}°");
    }
    eprintln!(
        "{file}: worst {:.2e} m, {:.2e}° over {samples} poses",
        worst.0, worst.1
    );
}

#[test]
fn the_shipped_arms_have_their_makers_kinematics() {
    for (config, file, tip) in [
        (
            "config/wx250s.toml",
            "wx250s.urdf",
            "wx250s/ee_gripper_link",
        ),
        (
            "config/vx300s.toml",
            "vx300s.urdf",
            "vx300s/ee_gripper_link",
        ),
        (
            "config/open_manipulator_x.toml",
            "open_manipulator_x.urdf",
            "end_effector_link",
        ),
    ] {
        same_fk(&common::load(config), &robots().join(file), tip, 300);
    }
}

#[test]
fn the_widowx_250_imports_exactly() {
    fk_matches("wx250s.urdf", "wx250s/ee_gripper_link", 500);
}

#[test]
fn the_viperx_300_imports_exactly() {
    fk_matches("vx300s.urdf", "vx300s/ee_gripper_link", 500);
}

#[test]
fn the_open_manipulator_x_imports_exactly() {
    fk_matches("open_manipulator_x.urdf", "end_effector_link", 500);
}

#[test]
fn the_so_100_with_its_arbitrary_rpy_frames_imports_exactly() {
    fk_matches("so100.urdf", "jaw", 500);
    // Also to a link whose frame is off the last joint's.
    fk_matches("so100.urdf", "gripper", 200);
}

#[test]
fn names_limits_and_kinds_come_from_the_urdf() {
    let (status, err, config, _dir) = import(
        &robots().join("wx250s.urdf"),
        &["--tip", "wx250s/ee_gripper_link"],
    );
    assert_eq!(status, 0, "{err}");
    let config = config.unwrap_or_else(|| panic!("nothing written"));
    let sk = &config.skeleton;
    let names: Vec<&str> = sk.dofs().iter().map(|d| d.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "waist",
            "shoulder",
            "elbow",
            "forearm_roll",
            "wrist_angle",
            "wrist_rotate"
        ]
    );
    let kinds: Vec<&str> = sk.joints().iter().map(|j| j.kind.name()).collect();
    assert_eq!(
        kinds,
        ["twist", "hinge", "hinge", "twist", "hinge", "twist"]
    );
    let shoulder = &sk.dofs()[1];
    assert!((shoulder.limits.min_rad - -1.884_955_592_153_875_9).abs() < 1e-12);
    assert!((shoulder.limits.max_rad - 1.989_675_347_273_535_8).abs() < 1e-12);
    assert_eq!(shoulder.home_rad, 0.0);
    assert!(
        sk.dofs().iter().all(|d| d.movable),
        "no servos: the IK moves every DOF"
    );
    assert!(config.actuators.is_empty());
    // `check` accepts it.
    let p = _dir.path().join("imported.toml").display().to_string();
    let out = armctl(&["-c", &p, "check"], None);
    assert_eq!(code(&out), 0, "{}", stderr(&out));
}

#[test]
fn a_continuous_joint_gets_a_full_turn_and_home_is_clamped_into_the_limits() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let urdf = dir.path().join("two.urdf");
    std::fs::write(
        &urdf,
        r#"<robot name="two">
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="spin" type="continuous"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/></joint>
  <joint name="lift" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.2 0 0" rpy="0.3 0.2 0.1"/><axis xyz="0.6 0.8 0"/>
    <limit lower="0.5" upper="1.5" effort="1" velocity="1"/></joint>
</robot>"#,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let (status, err, config, _d) = import(&urdf, &[]);
    assert_eq!(status, 0, "{err}");
    let config = config.unwrap_or_else(|| panic!("nothing written"));
    let dofs = config.skeleton.dofs();
    assert_eq!(
        (dofs[0].limits.min_rad, dofs[0].limits.max_rad),
        (-std::f64::consts::PI, std::f64::consts::PI)
    );
    assert!(
        (dofs[1].home_rad - 0.5).abs() < 1e-12,
        "home 0 clamped to the lower limit"
    );
}

fn refused(urdf_text: &str, args: &[&str], words: &[&str]) {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let urdf = dir.path().join("bad.urdf");
    std::fs::write(&urdf, urdf_text).unwrap_or_else(|e| panic!("{e}"));
    let (status, err, config, _d) = import(&urdf, args);
    assert_eq!(status, 5, "{err}");
    assert!(config.is_none(), "nothing is written on a refusal");
    for w in words {
        assert!(err.contains(w), "`{w}` not in: {err}");
    }
}

const HEAD: &str = r#"<robot name="r">
  <link name="base"/><link name="a"/><link name="b"/>
"#;

#[test]
fn every_refusal_names_the_joint_or_link_and_writes_nothing() {
    let omx = robots().join("open_manipulator_x.urdf");
    // A prismatic joint on the chain (the OMX's finger).
    let (status, err, config, _d) = import(&omx, &["--tip", "gripper_left_link"]);
    assert_eq!(status, 5, "{err}");
    assert!(config.is_none());
    assert!(
        err.contains("gripper_left_joint") && err.contains("prismatic"),
        "{err}"
    );
    assert!(err.contains("line "), "the line is named: {err}");
    // A mimic joint on the chain.
    refused(
        &format!("{HEAD}<joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>
  <joint name=\"j2\" type=\"revolute\"><parent link=\"a\"/><child link=\"b\"/><axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/><mimic joint=\"j1\"/></joint>
</robot>"),
        &[],
        &["joint `j2`", "mimic", "line 4"],
    );
    // A missing link.
    refused(
        &format!("{HEAD}<joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"nowhere\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>
</robot>"),
        &[],
        &["joint `j1`", "link `nowhere`"],
    );
    // A loop: one link the child of two joints.
    refused(
        &format!("{HEAD}<joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>
  <joint name=\"j2\" type=\"revolute\"><parent link=\"b\"/><child link=\"a\"/><axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>
</robot>"),
        &[],
        &["loop", "`a`"],
    );
    // Malformed XML.
    refused(
        "<robot name=\"r\"><link name=\"base\"></robot>",
        &[],
        &["not a readable URDF"],
    );
    // A revolute joint without a range.
    refused(
        &format!("{HEAD}<joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 1\"/><limit lower=\"1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>
</robot>"),
        &["--base", "base"],
        &["joint `j1`", "range"],
    );
    // A zero axis.
    refused(
        &format!("{HEAD}<joint name=\"j1\" type=\"revolute\"><parent link=\"base\"/><child link=\"a\"/><axis xyz=\"0 0 0\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>
</robot>"),
        &["--base", "base"],
        &["joint `j1`", "axis"],
    );
    // No such tip, an ambiguous tip (the candidates listed), nothing to turn.
    let wx = robots().join("wx250s.urdf");
    let (status, err, _, _d) = import(&wx, &["--tip", "hand"]);
    assert_eq!(status, 5);
    assert!(err.contains("--tip hand"), "{err}");
    let (status, err, _, _d) = import(&wx, &[]);
    assert_eq!(status, 5);
    assert!(
        err.contains("which tip?") && err.contains("wx250s/ee_gripper_link"),
        "{err}"
    );
    let (status, err, _, _d) = import(
        &wx,
        &[
            "--base",
            "wx250s/gripper_bar_link",
            "--tip",
            "wx250s/ee_gripper_link",
        ],
    );
    assert_eq!(status, 5);
    assert!(err.contains("nothing to turn"), "{err}");
    let (status, err, _, _d) = import(
        &wx,
        &[
            "--base",
            "wx250s/ee_gripper_link",
            "--tip",
            "wx250s/base_link",
        ],
    );
    assert_eq!(status, 5);
    assert!(err.contains("does not hang below"), "{err}");
}

#[test]
fn an_existing_file_is_kept_without_force() {
    let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
    let out = dir.path().join("arm.toml");
    std::fs::write(&out, "# mine\n").unwrap_or_else(|e| panic!("{e}"));
    let file = robots()
        .join("open_manipulator_x.urdf")
        .display()
        .to_string();
    let o = out.display().to_string();
    let args = [
        "import",
        "urdf",
        file.as_str(),
        "--tip",
        "end_effector_link",
        "-o",
        o.as_str(),
    ];
    let run = armctl(&args, None);
    assert_eq!(code(&run), 5, "{}", stderr(&run));
    assert!(stderr(&run).contains("--force"));
    assert_eq!(
        std::fs::read_to_string(&out).unwrap_or_default(),
        "# mine\n"
    );
    let mut forced = args.to_vec();
    forced.push("--force");
    let run = armctl(&forced, None);
    assert_eq!(code(&run), 0, "{}", stderr(&run));
    assert!(ArmConfig::load(&out).is_ok());
}

/// Whether two rotations are the same within `eps` (compared by the axes
/// they turn: `angle_between` is NaN for equal quaternions whose dot product
/// rounds above 1).
fn same_rotation(a: DQuat, b: DQuat, eps: f64) -> bool {
    [DVec3::X, DVec3::Y, DVec3::Z]
        .iter()
        .all(|&v| (a * v - b * v).length() < eps)
}

/// The kinematic content of a config, for comparing two of them.
fn same_config(a: &ArmConfig, b: &ArmConfig) {
    let (sa, sb) = (&a.skeleton, &b.skeleton);
    assert_eq!(a.name, b.name);
    assert_eq!(sa.joints().len(), sb.joints().len());
    for (ja, jb) in sa.joints().iter().zip(sb.joints()) {
        assert_eq!(
            (&ja.name, ja.kind, ja.parent),
            (&jb.name, jb.kind, jb.parent)
        );
        assert!((ja.offset_m - jb.offset_m).length() < 1e-9, "{}", ja.name);
        assert!(same_rotation(ja.rest, jb.rest, 1e-9), "{}", ja.name);
        assert!(
            (ja.orientation - jb.orientation).length() < 1e-9,
            "{}",
            ja.name
        );
    }
    for (ba, bb) in sa.bones().iter().zip(sb.bones()) {
        assert_eq!(ba.name, bb.name);
        assert!((ba.length_m - bb.length_m).abs() < 1e-9);
    }
    for (da, db) in sa.dofs().iter().zip(sb.dofs()) {
        assert_eq!((&da.name, da.axis), (&db.name, db.axis));
        assert!((da.limits.min_rad - db.limits.min_rad).abs() < 1e-9);
        assert!((da.limits.max_rad - db.limits.max_rad).abs() < 1e-9);
        assert!((da.home_rad - db.home_rad).abs() < 1e-9);
    }
    assert_eq!(a.ik.effector, b.ik.effector);
    assert!((a.ik.tool.point_m - b.ik.tool.point_m).length() < 1e-9);
    assert!(same_rotation(a.ik.tool.rotation, b.ik.tool.rotation, 1e-9));
    assert!((a.ik.pointer_local - b.ik.pointer_local).length() < 1e-9);
}

#[test]
fn import_then_export_then_import_gives_the_same_config() {
    for (file, tip) in [
        ("wx250s.urdf", "wx250s/ee_gripper_link"),
        ("vx300s.urdf", "vx300s/ee_gripper_link"),
        ("open_manipulator_x.urdf", "end_effector_link"),
        ("so100.urdf", "jaw"),
    ] {
        let (status, err, first, dir) = import(&robots().join(file), &["--tip", tip]);
        assert_eq!(status, 0, "{err}");
        let first = first.unwrap_or_else(|| panic!("nothing written"));
        let config = dir.path().join("imported.toml").display().to_string();
        let exported = dir.path().join("exported.urdf");
        let e = exported.display().to_string();
        let run = armctl(&["-c", &config, "export", "urdf", "-o", &e], None);
        assert_eq!(code(&run), 0, "{}", stderr(&run));
        let (status, err, second, _d) = import(&exported, &["--tip", "tip"]);
        assert_eq!(status, 0, "{file}: {err}");
        same_config(&first, &second.unwrap_or_else(|| panic!("nothing written")));
    }
}
