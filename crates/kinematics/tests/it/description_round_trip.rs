//! Any chain gpcal can describe writes to TOML and URDF and reads back to the
//! same motion: random geometries of every kind, prismatic joints, flipped
//! directions, offsets, and a base and tool.

use glam::{DAffine3, DVec3};
use gpcal_kinematics::{Geometry, Joint, JointKind, Robot, rotation_from_rpy};
use gpcal_kinematics::{LinkMass, Masses, Payload};
use rand::{Rng, RngExt, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn frame(rng: &mut impl Rng) -> DAffine3 {
    DAffine3 {
        matrix3: rotation_from_rpy([
            rng.random_range(-3.0..3.0),
            rng.random_range(-1.5..1.5),
            rng.random_range(-3.0..3.0),
        ]),
        translation: DVec3::new(
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
        ),
    }
}

fn random_robot(seed: u64) -> Robot {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let dof = rng.random_range(1..8);
    let joints = (0..dof)
        .map(|i| {
            let (d, a, alpha) = (
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                rng.random_range(-3.0..3.0),
            );
            let geometry = match rng.random_range(0..4) {
                0 => Geometry::Dh { d, a, alpha },
                1 => Geometry::ModifiedDh { a, alpha, d },
                2 => Geometry::Hayati {
                    d,
                    a,
                    alpha,
                    beta: rng.random_range(-0.1..0.1),
                },
                _ => Geometry::Origin {
                    origin: frame(&mut rng),
                    axis: DVec3::new(
                        rng.random_range(-1.0..1.0),
                        rng.random_range(-1.0..1.0),
                        rng.random_range(0.1..1.0),
                    )
                    .normalize(),
                },
            };
            let kind = if rng.random_bool(0.2) {
                JointKind::Prismatic
            } else {
                JointKind::Revolute
            };
            Joint {
                name: format!("joint {i} \"<&>\""),
                kind,
                geometry,
                offset: rng.random_range(-0.3..0.3),
                direction: if rng.random_bool(0.3) { -1.0 } else { 1.0 },
                limits: (rng.random_range(-3.0..-0.5), rng.random_range(0.5..3.0)),
            }
        })
        .collect::<Vec<Joint>>();
    let masses = Masses {
        links: rng.random_bool(0.5).then(|| {
            (0..dof)
                .map(|_| LinkMass {
                    mass_kg: rng.random_range(0.0..20.0),
                    com_m: [
                        rng.random_range(-0.3..0.3),
                        rng.random_range(-0.3..0.3),
                        rng.random_range(-0.3..0.3),
                    ],
                })
                .collect()
        }),
        payload: rng.random_bool(0.5).then(|| Payload {
            mass_kg: rng.random_range(0.0..5.0),
            com_m: [0.0, rng.random_range(-0.1..0.1), 0.05],
        }),
    };
    Robot {
        name: format!("random <{seed}> & \"co\""),
        source: "a test -- with dashes".into(),
        joints,
        base: frame(&mut rng),
        tool: frame(&mut rng),
        masses,
    }
}

fn assert_same_motion(a: &Robot, b: &Robot, tolerance: f64, seed: u64) {
    let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 0xabc);
    for _ in 0..20 {
        let q: Vec<f64> = a
            .joints
            .iter()
            .map(|j| rng.random_range(j.limits.0..j.limits.1))
            .collect();
        let (pa, pb) = (a.fk(&q).unwrap(), b.fk(&q).unwrap());
        assert!(
            (pa.translation - pb.translation).length() < tolerance
                && pa.matrix3.abs_diff_eq(pb.matrix3, tolerance),
            "seed {seed}: {pa:?} vs {pb:?}"
        );
    }
}

#[test]
fn random_chains_read_back_from_toml_and_urdf() {
    for seed in 0..300 {
        let robot = random_robot(seed);
        robot.check_description().unwrap();
        let toml = robot.to_toml();
        let back = Robot::from_toml(&toml, "r.toml").unwrap();
        assert_eq!(back.name, robot.name);
        assert_eq!(back.dof(), robot.dof());
        assert_eq!(back.masses, robot.masses, "seed {seed}");
        assert_same_motion(&robot, &back, 1e-12, seed);
        // Frames are stored as roll, pitch, yaw: the motion agrees to rounding;
        // every other number is written and read back bit for bit.
        for (a, b) in robot.joints.iter().zip(&back.joints) {
            if !matches!(a.geometry, Geometry::Origin { .. }) {
                assert_eq!(a, b, "seed {seed}");
            }
        }
        let urdf = robot.to_urdf();
        let back = Robot::from_urdf(&urdf, "r.urdf", None)
            .unwrap_or_else(|e| panic!("seed {seed}: {e}\n{urdf}"));
        assert_eq!(back.name, robot.name);
        assert_eq!(back.joint_kinds(), robot.joint_kinds());
        assert_same_motion(&robot, &back, 1e-9, seed);
    }
}

/// Masses every joint or none, each with its centre of mass, the payload with
/// its own: anything else is refused naming the place.
#[test]
fn incomplete_masses_are_refused_by_place() {
    let robot = gpcal_kinematics::builtin("puma560").unwrap();
    let text = robot.to_toml();
    assert!(text.contains("mass_kg = 17.4"), "{text}");
    let cases = [
        (
            text.replacen("mass_kg = 17.4\n", "", 1),
            "joint 2",
            "no mass_kg, but 5 other joint(s)",
        ),
        (
            text.replacen(
                "mass_kg = 4.8\ncom = [-0.0203, -0.0141, 0.07]\n",
                "mass_kg = 4.8\n",
                1,
            ),
            "joint 3",
            "mass_kg without com",
        ),
        (
            text.replacen("mass_kg = 4.8", "mass_kg = -4.8", 1),
            "joint 3",
            "is not a mass",
        ),
        (
            text.replacen("\n[[joint]]", "\n[payload]\nmass_kg = 2.0\n\n[[joint]]", 1),
            "r.toml",
            "[payload] has a mass but no com",
        ),
        (
            text.replacen(
                "\n[[joint]]",
                "\n[payload]\nmass_kg = 2.0\ncom = [0.0, 0.1]\n\n[[joint]]",
                1,
            ),
            "r.toml",
            "has 2 values",
        ),
    ];
    for (bad, place, message) in cases {
        let e = Robot::from_toml(&bad, "r.toml").unwrap_err().to_string();
        assert!(e.contains(place) && e.contains(message), "{e}");
    }
    // Renaming a robot keeps its masses: they are the description's.
    let renamed = text.replacen("name = \"Puma 560\"", "name = \"my arm\"", 1);
    assert_eq!(
        Robot::from_toml(&renamed, "r.toml").unwrap().masses,
        robot.masses
    );
}
