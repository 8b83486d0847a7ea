//! URDF robots: the shipped files load, agree with the DH files of the same robots, a DH robot
//! written as URDF and read back gives the same model, fixed joints and rotated inertials are
//! honoured, and what is refused is named.
//!
//! Error model: two paths to the same rigid-body quantities (DH formulas vs placements parsed
//! from decimal text, rpy angles recomputed) differ by rounding of O(n) products of unit-size
//! factors, ~1e-15 relative; `1e-12` relative to the entries' scale leaves a margin of ~100
//! while a wrong placement, axis or inertia moves entries by their own size.

// index loops mirror the matrix formulas
#![allow(clippy::needless_range_loop)]

use brunovsky_robot::{Geometry, JointType, Model, ModelOptions, Robot, RobotError};
use nalgebra::Matrix4;

fn robots_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots")
}

mod common;
use common::Rng;

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |a, x| a.max(x.abs()))
}

#[test]
fn shipped_urdfs_load_as_serial_chains() {
    let panda = Robot::load(robots_dir().join("panda.urdf")).unwrap();
    assert_eq!(panda.geometry, Geometry::Urdf);
    assert_eq!(panda.dof(), 7);
    assert_eq!(panda.joints[0].name, "panda_joint1");
    assert_eq!(panda.joints[3].limits, Some((-3.0718, -0.0698)));
    // panda_link7 (0.735522 kg) plus the fixed hand (0.73 kg) in joint 7's body
    assert!((panda.joints[6].mass - (0.735522 + 0.73)).abs() < 1e-12);
    assert!((panda.joints[0].viscous - 0.003).abs() < 1e-15);
    // the fixed links end in one leaf, panda_hand_tcp: 0.107 + 0.1034 m along z_7, -pi/4 about it
    let tool = panda.tool.expect("panda_hand_tcp as the tool");
    assert!(
        (tool.xyz[2] - (0.107 + 0.1034)).abs() < 1e-15
            && (tool.rpy[2] + std::f64::consts::FRAC_PI_4).abs() < 1e-15
    );
    let ur5 = Robot::load(robots_dir().join("ur5.urdf")).unwrap();
    assert_eq!(ur5.dof(), 6);
    assert!(ur5.joints.iter().all(|j| j.kind == JointType::Revolute));
    assert_eq!(ur5.joints[5].name, "wrist_3_joint");
    // ee_link and tool0 are two leaves: no tool is chosen
    assert_eq!(ur5.tool, None);
}

/// Franka's URDF link frames are the frames of its modified DH table (`panda.toml`): at random
/// configurations link frames 1..6 agree, and DH frame 7 (whose `d = 0.107` is the flange) is
/// the URDF's `panda_link8`, 0.107 m along `z` of `panda_link7` on the fixed `panda_joint8`.
#[test]
fn panda_urdf_frames_equal_the_dh_frames() {
    let dh = Model::new(Robot::load(robots_dir().join("panda.toml")).unwrap()).unwrap();
    let urdf = Model::new(Robot::load(robots_dir().join("panda.urdf")).unwrap()).unwrap();
    let (mut wa, mut wb) = (dh.compiled.workspace(), urdf.compiled.workspace());
    let mut rng = Rng(3);
    let (mut fa, mut fb) = (vec![Matrix4::zeros(); 7], vec![Matrix4::zeros(); 7]);
    for _ in 0..10 {
        let q = rng.vec(7, -3.0, 3.0);
        dh.compiled.frames(&mut wa, &q, &mut fa);
        urdf.compiled.frames(&mut wb, &q, &mut fb);
        let mut flange = Matrix4::identity();
        flange[(2, 3)] = 0.107;
        for i in 0..7 {
            let urdf_frame = if i == 6 { fb[i] * flange } else { fb[i] };
            let d = max_abs((fa[i] - urdf_frame).iter().copied());
            assert!(d < 1e-12, "frame {}: DH vs URDF differ by {d:e} at {q:?}", i + 1);
        }
        // and the numeric forward kinematics of the URDF geometry (P J(q) B) agrees too
        let num = urdf.robot.fkine_all(&q);
        for i in 0..7 {
            let d = max_abs((num[i] - fb[i]).iter().copied());
            assert!(d < 1e-12, "frame {}: numeric vs compiled differ by {d:e}", i + 1);
        }
    }
}

/// Each shipped DH robot written as URDF (`Robot::to_urdf`) and read back is the same rigid-body
/// model: M, C, G, tau, forward dynamics and the end-effector pose agree at random states.
#[test]
fn dh_robots_written_as_urdf_read_back_to_the_same_model() {
    let rigid = ModelOptions { armature: false };
    for name in ["planar3r.toml", "puma560.toml", "panda.toml"] {
        let robot = Robot::load(robots_dir().join(name)).unwrap();
        let text = robot.to_urdf();
        let mut back = Robot::parse_urdf(&text, name).unwrap();
        // URDF has no gravity element: the file's own is the default (0, 0, -9.81)
        back.gravity = robot.gravity;
        assert_eq!(back.dof(), robot.dof(), "{name}");
        let a = Model::with_options(robot, rigid).unwrap();
        let b = Model::with_options(back, rigid).unwrap();
        let n = a.dof();
        let mut rng = Rng(11);
        let (mut wa, mut wb) = (a.compiled.workspace(), b.compiled.workspace());
        for _ in 0..5 {
            let q = rng.vec(n, -3.0, 3.0);
            let qd = rng.vec(n, -2.0, 2.0);
            let qdd = rng.vec(n, -2.0, 2.0);
            let (ea, eb) = (a.evaluate(&q, &qd), b.evaluate(&q, &qd));
            let scale = 1.0 + max_abs(ea.m.iter().copied()) + max_abs(ea.g.iter().copied());
            let tol = 1e-12 * scale * (1.0 + max_abs(qd.iter().copied())).powi(2);
            for (what, x, y) in [
                ("M", ea.m.as_slice(), eb.m.as_slice()),
                ("C", ea.c.as_slice(), eb.c.as_slice()),
                ("G", ea.g.as_slice(), eb.g.as_slice()),
                ("T", ea.t.as_slice(), eb.t.as_slice()),
            ] {
                let d = max_abs(x.iter().zip(y).map(|(u, v)| u - v));
                assert!(d < tol, "{name}: {what} differs by {d:e} (tol {tol:e})");
            }
            let (mut ta, mut tb) = (vec![0.0; n], vec![0.0; n]);
            a.compiled.inverse_dynamics(&mut wa, &q, &qd, &qdd, &mut ta);
            b.compiled.inverse_dynamics(&mut wb, &q, &qd, &qdd, &mut tb);
            let d = max_abs(ta.iter().zip(&tb).map(|(u, v)| u - v));
            assert!(d < tol, "{name}: tau differs by {d:e}");
            let (mut qa, mut qb) = (vec![0.0; n], vec![0.0; n]);
            a.compiled.forward_dynamics(&mut wa, &q, &qd, &ta, &mut qa);
            b.compiled.forward_dynamics(&mut wb, &q, &qd, &ta, &mut qb);
            let d = max_abs(qa.iter().zip(&qb).map(|(u, v)| u - v));
            assert!(
                d < 1e-9 * (1.0 + max_abs(qa.iter().copied())),
                "{name}: qdd differs by {d:e}"
            );
        }
    }
}

fn link(name: &str, mass: f64, xyz: &str, rpy: &str, ixx: f64, iyy: f64, izz: f64) -> String {
    format!(
        r#"<link name="{name}"><inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{mass}"/><inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial></link>"#
    )
}

fn joint(name: &str, kind: &str, parent: &str, child: &str, xyz: &str, rpy: &str, axis: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><origin xyz="{xyz}" rpy="{rpy}"/><parent link="{parent}"/><child link="{child}"/><axis xyz="{axis}"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>"#
    )
}

fn robot(parts: &[String]) -> String {
    format!("<robot name=\"t\">{}</robot>", parts.concat())
}

fn model_of(src: &str) -> Model {
    Model::new(Robot::parse_urdf(src, "t.urdf").unwrap()).unwrap()
}

/// A link hung on a fixed joint is the same body as its inertia merged by hand; an inertial
/// rotated by rpy is the same as the rotated tensor written out; an unnormalized axis is
/// normalized.
#[test]
fn fixed_joints_inertial_rotations_and_axes_are_honoured() {
    let base = link("base", 5.0, "0 0 0", "0 0 0", 1.0, 1.0, 1.0);
    // two point-ish masses: 1 kg at x = 0.5 on link a, 2 kg at x = 1 on link b fixed to a
    let split = robot(&[
        base.clone(),
        link("a", 1.0, "0.5 0 0", "0 0 0", 0.01, 0.01, 0.01),
        link("b", 2.0, "0 0 0", "0 0 0", 0.02, 0.02, 0.02),
        joint("j1", "revolute", "base", "a", "0 0 0.1", "0 0 0", "0 0 1"),
        r#"<joint name="f" type="fixed"><origin xyz="1 0 0" rpy="0 0 0.3"/><parent link="a"/><child link="b"/></joint>"#.to_string(),
    ]);
    // merged: m = 3, c = (0.5 + 2)/3 in x; I_zz about c = 0.01 + 0.02 + 1 (0.5 - c)^2 + 2 (1 - c)^2
    let c = 2.5 / 3.0;
    let izz = 0.03 + (0.5 - c) * (0.5 - c) + 2.0 * (1.0 - c) * (1.0 - c);
    let iyy = izz; // the same parallel-axis terms about y
    let merged = robot(&[
        base.clone(),
        link("a", 3.0, &format!("{c:?} 0 0"), "0 0 0", 0.03, iyy, izz),
        joint("j1", "revolute", "base", "a", "0 0 0.1", "0 0 0", "0 0 1"),
    ]);
    let (ms, mm) = (model_of(&split), model_of(&merged));
    let (es, em) = (ms.evaluate(&[0.7], &[0.4]), mm.evaluate(&[0.7], &[0.4]));
    assert!(
        (es.m[(0, 0)] - em.m[(0, 0)]).abs() < 1e-12,
        "{} vs {}",
        es.m,
        em.m
    );
    assert!((es.m[(0, 0)] - (0.01 + 0.02 + 0.25 + 2.0)).abs() < 1e-12);

    // rotated inertial: diag(1, 2, 3) turned by yaw pi/2 about z is diag(2, 1, 3); with a
    // horizontal axis x the joint sees I_xx
    let turned = robot(&[
        base.clone(),
        link("a", 1.0, "0 0 0", "0 0 1.5707963267948966", 1.0, 2.0, 3.0),
        joint("j1", "revolute", "base", "a", "0 0 0", "0 0 0", "2 0 0"),
    ]);
    let m = model_of(&turned).evaluate(&[0.2], &[0.0]).m[(0, 0)];
    assert!((m - 2.0).abs() < 1e-12, "I_xx of the turned inertial = {m}");

    // a prismatic joint along an unnormalized axis moves 1 m per unit of q
    let slider = robot(&[
        base,
        link("a", 4.0, "0 0 0", "0 0 0", 0.1, 0.1, 0.1),
        joint("j1", "prismatic", "base", "a", "0 0 0", "0 0 0", "0 3 4"),
    ]);
    let sm = model_of(&slider);
    let e = sm.evaluate(&[1.0], &[0.0]);
    assert!((e.t[(1, 3)] - 0.6).abs() < 1e-15 && (e.t[(2, 3)] - 0.8).abs() < 1e-15);
    // gravity (0, 0, -9.81) along the axis (0, 0.6, 0.8): G = m g 0.8
    assert!((e.g[0] - 4.0 * 9.81 * 0.8).abs() < 1e-12, "G = {}", e.g[0]);
}

fn refused(src: &str, needles: &[&str]) {
    match Robot::parse_urdf(src, "bad.urdf") {
        Err(e @ RobotError::Urdf { .. }) => {
            let text = e.to_string();
            assert!(text.starts_with("bad.urdf: "), "{text}");
            for n in needles {
                assert!(text.contains(n), "`{text}` should name `{n}`");
            }
        }
        other => panic!("expected a URDF error naming {needles:?}, got {other:?}"),
    }
}

#[test]
fn unsupported_urdfs_are_refused_with_joint_and_link_named() {
    let l = |n: &str| link(n, 1.0, "0 0 0", "0 0 0", 0.1, 0.1, 0.1);
    let j = |n: &str, p: &str, c: &str| joint(n, "revolute", p, c, "0 0 0", "0 0 0", "0 0 1");
    refused("<robot name=\"x\"><link", &["not a URDF robot"]);
    refused(
        &robot(&[
            l("base"),
            l("a"),
            joint("free", "floating", "base", "a", "0 0 0", "0 0 0", "0 0 1"),
        ]),
        &["joint `free`", "`base`", "`a`", "Floating"],
    );
    refused(
        &robot(&[
            l("base"),
            l("a"),
            joint("p", "planar", "base", "a", "0 0 0", "0 0 0", "0 0 1"),
        ]),
        &["joint `p`", "Planar"],
    );
    let mimic = r#"<joint name="m" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="j"/></joint>"#.to_string();
    refused(
        &robot(&[l("base"), l("a"), l("b"), j("j", "base", "a"), mimic]),
        &["joint `m`", "mimic"],
    );
    refused(
        &robot(&[
            l("base"),
            l("a"),
            l("b"),
            j("j1", "base", "a"),
            j("j2", "base", "b"),
        ]),
        &["branches", "`base`", "`j1`", "`j2`"],
    );
    // a branch behind a fixed joint is still a branch of the same body
    let fixed = r#"<joint name="f" type="fixed"><parent link="a"/><child link="c"/></joint>"#.to_string();
    refused(
        &robot(&[
            l("base"),
            l("a"),
            l("b"),
            l("c"),
            l("d"),
            j("j1", "base", "a"),
            j("j2", "a", "b"),
            fixed,
            j("j3", "c", "d"),
        ]),
        &["branches", "`j1`", "`j2`", "`j3`"],
    );
    refused(
        &robot(&[l("base"), j("j1", "base", "ghost")]),
        &["joint `j1`", "`ghost`", "not defined"],
    );
    refused(&robot(&[l("base"), l("a")]), &["2 root links", "base", "a"]);
    refused(&robot(&[l("base")]), &["no revolute"]);
    refused(
        &robot(&[
            l("base"),
            l("a"),
            joint("j", "revolute", "base", "a", "0 0 0", "0 0 0", "0 0 0"),
        ]),
        &["joint `j`", "axis", "not a direction"],
    );
    refused(
        &robot(&[
            l("base"),
            link("a", -1.0, "0 0 0", "0 0 0", 0.1, 0.1, 0.1),
            j("j", "base", "a"),
        ]),
        &["link `a`", "mass -1"],
    );
}
