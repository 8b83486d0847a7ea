//! Broken robot files: every error names the position, the key and what is valid.

use brunovsky_robot::{Robot, RobotError};

fn base() -> String {
    std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/planar3r.toml"),
    )
    .unwrap()
}

#[track_caller]
fn fails(src: &str, line: usize, needles: &[&str]) {
    match Robot::parse(src, "bad.toml") {
        Err(e @ RobotError::File { .. }) => {
            let RobotError::File { line: l, .. } = &e else {
                unreachable!()
            };
            let msg = e.to_string();
            assert_eq!(*l, line, "{msg}");
            assert!(msg.starts_with(&format!("bad.toml:{line}:")), "{msg}");
            for n in needles {
                assert!(msg.contains(n), "`{msg}` should contain `{n}`");
            }
        }
        other => panic!("expected a file error, got {other:?}"),
    }
}

/// The line of the first occurrence of `pat` (1-based).
fn line_of(src: &str, pat: &str) -> usize {
    src.lines().position(|l| l.contains(pat)).unwrap() + 1
}

#[test]
fn shipped_files_parse() {
    for f in ["planar3r.toml", "puma560.toml", "panda.toml"] {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../robots")
            .join(f);
        let r = Robot::load(&p).unwrap();
        assert!(!r.source.is_empty() && r.dof() >= 3, "{f}");
    }
}

#[test]
fn broken_files_are_reported_with_position_key_and_alternatives() {
    let src = base();
    let l = line_of(&src, "mass = 1");
    fails(
        &src.replacen("mass = 1\n", "mass = 1\nmas = 2\n", 1),
        l + 1,
        &["`mas`", "`mass`", "`inertia`"],
    );
    fails(
        &src.replacen("mass = 1\n", "mass = -1\n", 1),
        l,
        &["`mass`", "-1", ">= 0"],
    );
    fails(
        &src.replacen("mass = 1\n", "mass = \"heavy\"\n", 1),
        l,
        &["`mass`", "heavy"],
    );
    let t = line_of(&src, "type = \"revolute\"");
    fails(
        &src.replacen("\"revolute\"", "\"rotary\"", 1),
        t,
        &["rotary", "`revolute`", "`prismatic`"],
    );
    let c = line_of(&src, "convention");
    fails(
        &src.replacen("\"standard\"", "\"craig\"", 1),
        c,
        &["craig", "`standard`", "`modified`"],
    );
    let lim = line_of(&src, "limits");
    fails(
        &src.replacen("limits = [\"-pi\", \"pi\"]", "limits = [1, -1]", 1),
        lim,
        &["`limits`", "lo <= hi"],
    );
    let i = line_of(&src, "inertia");
    fails(
        &src.replacen(
            "inertia = { xx = 0, yy = \"1/12\", zz = \"1/12\" }",
            "inertia = { xx = 0, yy = -1, zz = 1 }",
            1,
        ),
        i,
        &["`inertia`", "positive semidefinite"],
    );
    fails(
        &src.replacen("inertia = { xx = 0,", "inertia = { xx = 0, xw = 1,", 1),
        i,
        &["`xw`", "`xy`"],
    );
    fails(
        &src.replacen("mass = 1\n", "mass = 1\ngear = 0\n", 1),
        l + 1,
        &["`gear`", "nonzero"],
    );
    fails(
        &src.replacen("alpha = 0\n", "alpha = \"pi/q\"\n", 1),
        line_of(&src, "alpha"),
        &["`alpha`", "`q`"],
    );
    fails(&src.replacen("name = \"planar 3R\"\n", "", 1), 1, &["`name`"]);
    fails(
        "name = \"x\"\nsource = \"y\"\nconvention = \"standard\"\njoint = []\n",
        4,
        &["`joint`", "at least one"],
    );
    fails("name = [\n", 1, &[]);
}

/// Arrays of a fixed size are strict: too many entries are an error as well as too few, and the
/// message names the key, the length given and the length required.
#[test]
fn arrays_have_their_exact_length() {
    let src = base();
    let g = line_of(&src, "gravity =");
    fails(
        &src.replacen("gravity = [0, -9.81, 0]", "gravity = [0, 0, -9.81, 0]", 1),
        g,
        &["`gravity`", "4 entries", "exactly 3", "m/s^2"],
    );
    fails(
        &src.replacen("gravity = [0, -9.81, 0]", "gravity = [-9.81]", 1),
        g,
        &["`gravity`", "1 entry", "exactly 3"],
    );
    let c = line_of(&src, "com =");
    fails(
        &src.replacen("com = [-0.5, 0, 0]", "com = [-0.5, 0, 0, 1]", 1),
        c,
        &["joint 1", "`com`", "4 entries", "exactly 3"],
    );
    let lim = line_of(&src, "limits");
    fails(
        &src.replacen("limits = [\"-pi\", \"pi\"]", "limits = [\"-pi\", 0, \"pi\"]", 1),
        lim,
        &["joint 1", "`limits`", "3 entries", "exactly 2"],
    );
    let m = line_of(&src, "mass = 1");
    fails(
        &src.replacen("mass = 1\n", "mass = 1\ncoulomb = [0.1]\n", 1),
        m + 1,
        &["joint 1", "`coulomb`", "1 entry", "exactly 2"],
    );
    let with_tool = src.replacen(
        "gravity = [0, -9.81, 0]\n",
        "gravity = [0, -9.81, 0]\n\n[tool]\nxyz = [0, 0, 0.1, 0]\n",
        1,
    );
    fails(
        &with_tool,
        line_of(&with_tool, "xyz"),
        &["`tool.xyz`", "4 entries", "exactly 3"],
    );
    let with_tool = src.replacen(
        "gravity = [0, -9.81, 0]\n",
        "gravity = [0, -9.81, 0]\n\n[tool]\nrpy = [0, 0]\n",
        1,
    );
    fails(
        &with_tool,
        line_of(&with_tool, "rpy"),
        &["`tool.rpy`", "2 entries", "exactly 3"],
    );
    // the exact lengths still parse, to the values written
    let ok = Robot::parse(
        &src.replacen(
            "gravity = [0, -9.81, 0]\n",
            "gravity = [0, -9.81, 0]\n\n[tool]\nxyz = [0, 0, 0.1]\nrpy = [0, 0, \"pi/2\"]\n",
            1,
        ),
        "ok.toml",
    )
    .unwrap();
    assert_eq!(ok.gravity, [0.0, -9.81, 0.0]);
    assert_eq!(ok.tool.unwrap().rpy[2], std::f64::consts::FRAC_PI_2);
}

/// The examples of `robots/README.md` are valid robot files and show what they say: one per DH
/// convention, revolute and prismatic joints, the tool and the drive keys.
#[test]
fn readme_examples_parse() {
    use brunovsky_robot::{DhConvention, JointType};
    let readme = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/README.md"),
    )
    .unwrap();
    let blocks: Vec<&str> = readme
        .split("```toml\n")
        .skip(1)
        .map(|b| b.split("```").next().unwrap())
        .collect();
    assert_eq!(blocks.len(), 2, "two examples");
    let robots: Vec<Robot> = blocks
        .iter()
        .enumerate()
        .map(|(i, b)| Robot::parse(b, &format!("README example {}", i + 1)).unwrap())
        .collect();
    assert_eq!(robots[0].convention(), Some(DhConvention::Standard));
    assert!(robots[0].joints.iter().all(|j| j.kind == JointType::Revolute));
    assert_eq!(robots[1].convention(), Some(DhConvention::Modified));
    assert_eq!(robots[1].joints[0].kind, JointType::Prismatic);
    assert_eq!(robots[1].joints[1].kind, JointType::Revolute);
    assert_eq!(robots[1].joints[0].limits, Some((0.0, 0.5)));
    assert_eq!(robots[1].joints[0].coulomb, [1.0, -1.0]);
    assert_eq!(robots[1].joints[1].gear, 50.0);
    assert_eq!(robots[1].tool.unwrap().xyz, [0.3, 0.0, 0.0]);
    // the end effector of the slide-and-wrist example: height d = q1 + 0.2, reach 0.3 m along
    // the wrist's x (the tool), as the README describes
    let t = robots[1].fkine_all(&[0.1, std::f64::consts::FRAC_PI_2]);
    let e = t.last().unwrap();
    assert!(
        (e[(0, 3)]).abs() < 1e-12 && (e[(1, 3)] - 0.3).abs() < 1e-12,
        "{e}"
    );
    assert!((e[(2, 3)] - 0.3).abs() < 1e-12, "{e}");
}
