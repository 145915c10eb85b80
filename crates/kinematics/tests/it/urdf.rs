//! URDF import: a hand-checked planar arm, and every built-in written as URDF
//! (DH links as joint origins) reproducing its own forward kinematics.

use std::f64::consts::FRAC_PI_2;
use std::fmt::Write as _;

use glam::{DAffine3, DVec3};
use gpcal_kinematics::{BUILTIN_NAMES, Geometry, Robot, builtin, rpy_from_rotation};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

const PLANAR: &str = r#"<robot name="planar">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="tip"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="fore"/><child link="tip"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>
</robot>"#;

#[test]
fn planar_arm_lands_where_geometry_says() {
    let robot = Robot::from_urdf(PLANAR, "planar.urdf", None).unwrap();
    assert_eq!(robot.dof(), 2);
    let p = robot.fk(&[FRAC_PI_2, 0.0]).unwrap().translation;
    assert!((p - DVec3::new(0.0, 1.5, 0.2)).length() < 1e-12, "{p}");
    let p = robot.fk(&[0.0, -FRAC_PI_2]).unwrap().translation;
    assert!((p - DVec3::new(1.0, -0.5, 0.2)).length() < 1e-12, "{p}");
}

fn xyz_rpy(t: &DAffine3) -> String {
    let rpy = rpy_from_rotation(&t.matrix3);
    format!(
        r#"xyz="{} {} {}" rpy="{} {} {}""#,
        t.translation.x, t.translation.y, t.translation.z, rpy[0], rpy[1], rpy[2]
    )
}

/// A standard-DH robot as URDF: joint i's origin is link i-1's fixed part.
fn as_urdf(robot: &Robot) -> String {
    let mut text = String::from("<robot name=\"converted\">\n<link name=\"l0\"/>\n");
    let mut previous = DAffine3::IDENTITY;
    for (i, joint) in robot.joints.iter().enumerate() {
        let Geometry::Dh { d, a, alpha } = joint.geometry else {
            panic!("standard DH expected")
        };
        let origin = previous * DAffine3::from_rotation_z(joint.offset);
        writeln!(
            text,
            r#"<link name="l{n}"/><joint name="j{n}" type="revolute"><parent link="l{i}"/><child link="l{n}"/><origin {o}/><axis xyz="0 0 1"/><limit lower="{lo}" upper="{hi}" effort="1" velocity="1"/></joint>"#,
            n = i + 1,
            o = xyz_rpy(&origin),
            lo = joint.limits.0,
            hi = joint.limits.1
        )
        .unwrap();
        previous =
            DAffine3::from_translation(DVec3::new(a, 0.0, d)) * DAffine3::from_rotation_x(alpha);
    }
    let n = robot.dof();
    writeln!(
        text,
        r#"<link name="flange"/><joint name="fixed" type="fixed"><parent link="l{n}"/><child link="flange"/><origin {}/></joint>"#,
        xyz_rpy(&previous)
    )
    .unwrap();
    text.push_str("</robot>\n");
    text
}

#[test]
fn builtins_written_as_urdf_keep_their_kinematics() {
    let mut rng = Pcg64Mcg::seed_from_u64(21);
    for name in BUILTIN_NAMES {
        let robot = builtin(name).unwrap();
        let imported = Robot::from_urdf(&as_urdf(&robot), "converted.urdf", None).unwrap();
        assert_eq!(imported.dof(), 6);
        for _ in 0..200 {
            let q: Vec<f64> = robot
                .joints
                .iter()
                .map(|j| rng.random_range(j.limits.0..j.limits.1))
                .collect();
            let (a, b) = (robot.fk(&q).unwrap(), imported.fk(&q).unwrap());
            assert!(a.abs_diff_eq(b, 1e-12), "{name}");
            // The Jacobian too (origin joints take the other axis rule).
            let (ja, jb) = (robot.jacobian(&q).unwrap(), imported.jacobian(&q).unwrap());
            for (ca, cb) in ja.columns.iter().zip(&jb.columns) {
                for k in 0..6 {
                    assert!((ca[k] - cb[k]).abs() < 1e-12, "{name}");
                }
            }
        }
    }
}

#[test]
fn bad_urdf_is_reported() {
    let msg = |text: &str| {
        Robot::from_urdf(text, "x.urdf", None)
            .unwrap_err()
            .to_string()
    };
    assert!(msg("<robot name=\"x\"><link name=\"a\"/>").starts_with("x.urdf: "));
    let branching = PLANAR.replace(
        "</robot>",
        r#"<link name="extra"/><joint name="side" type="fixed"><parent link="upper"/><child link="extra"/></joint></robot>"#,
    );
    assert!(
        msg(&branching).contains("branches at link `upper`"),
        "{}",
        msg(&branching)
    );
    assert_eq!(
        Robot::from_urdf(&branching, "x.urdf", Some("tip"))
            .unwrap()
            .dof(),
        2
    );
    let floating = PLANAR.replace(r#"type="continuous""#, r#"type="floating""#);
    assert!(
        msg(&floating).contains("Floating joints are not serial-chain joints"),
        "{}",
        msg(&floating)
    );
    let reversed = PLANAR.replace(r#"lower="-3" upper="3""#, r#"lower="3" upper="-3""#);
    assert!(
        msg(&reversed).contains("limits [3, -3] are not a finite range"),
        "{}",
        msg(&reversed)
    );
}

#[test]
fn broken_trees_and_numbers_are_refused_by_name() {
    let msg = |text: &str| {
        Robot::from_urdf(text, "bad.urdf", None)
            .unwrap_err()
            .to_string()
    };
    // A cycle below the root: the walk down would never end.
    let cycle = r#"<robot name="c">
      <link name="base"/><link name="a"/><link name="b"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="j3" type="revolute"><parent link="b"/><child link="a"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    </robot>"#;
    assert!(msg(cycle).contains("child of two joints"), "{}", msg(cycle));
    let ring = r#"<robot name="r">
      <link name="base"/><link name="a"/><link name="b"/>
      <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="b"/><child link="a"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    </robot>"#;
    let m = msg(ring);
    assert!(m.contains("bad.urdf") && !m.is_empty(), "{m}");
    let nan = PLANAR.replace(r#"xyz="1 0 0""#, r#"xyz="1 nan 0""#);
    assert!(
        msg(&nan).contains("joint `elbow`: <origin> has NaN"),
        "{}",
        msg(&nan)
    );
    let huge = PLANAR.replace(r#"xyz="1 0 0""#, r#"xyz="1e300 0 0""#);
    assert!(msg(&huge).contains("beyond 1000 m"), "{}", msg(&huge));
    let reversed = PLANAR.replace(r#"lower="-3" upper="3""#, r#"lower="3" upper="-3""#);
    assert!(
        msg(&reversed).contains("joint `shoulder`"),
        "{}",
        msg(&reversed)
    );
    for m in [msg(cycle), msg(ring), msg(&nan), msg("<robot")] {
        assert!(!m.contains('\n'), "one line: {m}");
    }
}

/// `<inertial>`s become link masses: each movable joint's child link with the
/// links fixed to it lumped in its frame; one that is not positive-definite
/// is refused naming the link.
#[test]
fn inertials_become_link_masses() {
    let inertial = |mass: f64, xyz: &str, diagonal: f64| {
        format!(
            r#"<inertial><origin xyz="{xyz}" rpy="0.3 0 0"/><mass value="{mass}"/><inertia ixx="{diagonal}" ixy="0" ixz="0" iyy="{diagonal}" iyz="0" izz="{diagonal}"/></inertial>"#
        )
    };
    let text = |fore: &str| {
        format!(
            r#"<robot name="planar">
  <link name="base">{}</link>
  <link name="upper">{}</link>
  <link name="fore">{fore}</link>
  <link name="tip">{}</link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="1 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="fore"/><child link="tip"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>
</robot>"#,
            inertial(50.0, "0 0 0", 1.0),
            inertial(4.0, "0.5 0 0", 0.1),
            inertial(1.0, "0.1 0.2 0", 0.01),
        )
    };
    let robot = Robot::from_urdf(&text(&inertial(2.0, "0.4 0 0", 0.05)), "p.urdf", None).unwrap();
    let links = robot.masses.links.as_ref().expect("masses");
    // The base's mass loads no joint; the tip's moves with the elbow.
    assert_eq!(links.len(), 2);
    assert_eq!((links[0].mass_kg, links[0].com_m), (4.0, [0.5, 0.0, 0.0]));
    assert_eq!(links[1].mass_kg, 3.0);
    let com = links[1].com_m;
    let want = [(2.0 * 0.4 + 1.0 * 0.6) / 3.0, 0.2 / 3.0, 0.0];
    for (g, w) in com.iter().zip(want) {
        assert!((g - w).abs() < 1e-12, "{com:?}");
    }
    let flat = inertial(2.0, "0.4 0 0", 0.0);
    let e = Robot::from_urdf(&text(&flat), "p.urdf", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("p.urdf") && e.contains("link `fore`") && e.contains("not positive-definite"),
        "{e}"
    );
    // Without inertials there are no masses.
    assert!(
        Robot::from_urdf(PLANAR, "p.urdf", None)
            .unwrap()
            .masses
            .links
            .is_none()
    );
}

/// A URDF as ROS users have them: names, meshes, materials, inertials,
/// effort and velocity limits, and a gripper whose second finger mimics the
/// first, off the tip.
fn dressed_urdf() -> String {
    let plain = builtin("ur5").unwrap().to_urdf();
    let mut urdf = urdf_rs::read_from_string(&plain).unwrap();
    urdf.materials.push(urdf_rs::Material {
        name: "blue".into(),
        color: Some(urdf_rs::Color {
            rgba: urdf_rs::Vec4([0.1, 0.2, 0.8, 1.0]),
        }),
        texture: None,
    });
    for (k, link) in urdf.links.iter_mut().enumerate() {
        link.name = format!("arm_{}", link.name);
        let mesh = |kind: &str| urdf_rs::Geometry::Mesh {
            filename: format!("package://arm/meshes/{kind}/link_{k}.dae"),
            scale: None,
        };
        link.visual.push(urdf_rs::Visual {
            name: Some(format!("v{k}")),
            origin: urdf_rs::Pose::default(),
            geometry: mesh("visual"),
            material: Some(urdf_rs::Material {
                name: "blue".into(),
                color: None,
                texture: None,
            }),
        });
        link.collision.push(urdf_rs::Collision {
            name: None,
            origin: urdf_rs::Pose::default(),
            geometry: mesh("collision"),
        });
        link.inertial.mass.value = 1.0 + k as f64;
        link.inertial.origin.xyz = urdf_rs::Vec3([0.01 * k as f64, 0.0, 0.02]);
        link.inertial.inertia.ixx = 0.01;
        link.inertial.inertia.iyy = 0.02;
        link.inertial.inertia.izz = 0.03;
    }
    for joint in &mut urdf.joints {
        joint.parent.link = format!("arm_{}", joint.parent.link);
        joint.child.link = format!("arm_{}", joint.child.link);
        joint.name = format!("arm_{}", joint.name);
        joint.limit.effort = 150.0;
        joint.limit.velocity = 3.15;
    }
    let mut finger = |name: &str, y: f64| {
        urdf.links.push(urdf_rs::Link {
            name: format!("{name}_link"),
            inertial: Default::default(),
            visual: Vec::new(),
            collision: Vec::new(),
        });
        let mut j = urdf.joints.last().unwrap().clone();
        j.name = name.into();
        j.joint_type = urdf_rs::JointType::Prismatic;
        j.parent.link = "arm_tool0".into();
        j.child.link = format!("{name}_link");
        j.origin.xyz = urdf_rs::Vec3([0.0, y, 0.05]);
        j.limit.lower = 0.0;
        j.limit.upper = 0.04;
        urdf.joints.push(j);
    };
    finger("finger_left", 0.01);
    finger("finger_right", -0.01);
    urdf.joints.last_mut().unwrap().mimic = Some(urdf_rs::Mimic {
        joint: "finger_left".into(),
        multiplier: Some(-1.0),
        offset: None,
    });
    urdf_rs::write_to_string(&urdf).unwrap()
}

#[test]
fn a_calibrated_urdf_changes_only_what_was_calibrated() {
    let original = dressed_urdf();
    let nominal = Robot::from_urdf(&original, "arm.urdf", Some("arm_tool0")).unwrap();
    assert_eq!(nominal.dof(), 6);
    assert!(nominal.masses.links.is_some());
    // A calibration's kind of change: every origin moved a little, home offsets.
    let mut calibrated = nominal.clone();
    for (i, joint) in calibrated.joints.iter_mut().enumerate() {
        if let Geometry::Origin { origin, axis } = joint.geometry {
            let nudge = DAffine3::from_translation(DVec3::new(1e-4, -2e-4, 3e-4 * i as f64))
                * DAffine3::from_rotation_y(2e-4);
            joint.geometry = Geometry::Origin {
                origin: origin * nudge,
                axis,
            };
        }
        joint.offset = 1e-3 * (i as f64 - 2.0);
    }
    let written = calibrated
        .calibrated_urdf(&original, "arm.urdf", Some("arm_tool0"))
        .unwrap();
    let back = Robot::from_urdf(&written, "cal.urdf", Some("arm_tool0")).unwrap();
    for k in 0..30 {
        let q: Vec<f64> = (0..6).map(|i| ((k * 5 + i * 2) as f64).sin()).collect();
        let (a, b) = (calibrated.fk(&q).unwrap(), back.fk(&q).unwrap());
        assert!(a.abs_diff_eq(b, 1e-12), "{a:?} vs {b:?}");
    }
    assert_eq!(back.masses, nominal.masses);
    let (before, after) = (
        urdf_rs::read_from_string(&original).unwrap(),
        urdf_rs::read_from_string(&written).unwrap(),
    );
    assert_eq!(after.name, before.name);
    assert_eq!(format!("{:?}", after.links), format!("{:?}", before.links));
    assert_eq!(
        format!("{:?}", after.materials),
        format!("{:?}", before.materials)
    );
    assert_eq!(after.joints.len(), before.joints.len());
    let chain: Vec<&str> = nominal.joints.iter().map(|j| j.name.as_str()).collect();
    for (a, b) in after.joints.iter().zip(&before.joints) {
        assert_eq!(a.name, b.name);
        if chain.contains(&a.name.as_str()) {
            // Only the calibrated quantities differ.
            let (mut a, mut b) = (a.clone(), b.clone());
            (a.origin, a.axis) = (b.origin.clone(), b.axis.clone());
            b.origin = a.origin.clone();
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
        } else {
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "{} changed", a.name);
        }
    }
    // Not the robot it was calibrated from: refused.
    let other = builtin("puma560").unwrap().to_urdf();
    let e = calibrated
        .calibrated_urdf(&other, "puma.urdf", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("puma.urdf") && e.contains("joints differ"),
        "{e}"
    );
}
