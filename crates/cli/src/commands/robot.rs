//! `gpcal robot list|show`: the built-in robots and description files.

use anyhow::Result;
use clap::Subcommand;
use gpcal_kinematics::{BUILTIN_NAMES, Robot, builtin};

#[derive(Subcommand)]
pub enum RobotCommand {
    /// List the built-in robots.
    List,
    /// Print a robot's description (TOML): a built-in name, a TOML file or a URDF file.
    Show {
        /// Built-in name (see `gpcal robot list`) or path to a description file.
        robot: String,
        /// Print URDF instead of gpcal's TOML description.
        #[arg(long)]
        urdf: bool,
    },
}

/// A built-in by name, or a description file by path (the library's rule).
pub fn load_robot(spec: &str) -> Result<Robot> {
    Ok(Robot::load(spec)?)
}

pub fn run(command: RobotCommand) -> Result<()> {
    match command {
        RobotCommand::List => {
            let mut text = format!(
                "{:<9} {:<20} {:<4} {:<16} source\n",
                "name", "robot", "dof", "closed-form ik"
            );
            for name in BUILTIN_NAMES {
                let robot = builtin(name).expect("listed built-in exists");
                let class = match robot.analytic_class() {
                    Some(gpcal_kinematics::AnalyticClass::SphericalWrist) => "spherical wrist",
                    Some(gpcal_kinematics::AnalyticClass::Ur) => "UR",
                    None => "numeric only",
                };
                text.push_str(&format!(
                    "{name:<9} {:<20} {:<4} {class:<16} {}\n",
                    robot.name,
                    robot.dof(),
                    robot.source
                ));
            }
            crate::output::print(&text)?;
        }
        RobotCommand::Show { robot, urdf } => {
            let robot = load_robot(&robot)?;
            crate::output::print(&if urdf {
                robot.to_urdf()
            } else {
                robot.to_toml()
            })?;
        }
    }
    Ok(())
}
