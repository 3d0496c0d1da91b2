//! armctl: a controller for robotic arms built from serial-bus servos
//! (Dynamixel's X series, Feetech's STS).
//!
//! The crate implements the skeleton model and the improved cyclic coordinate
//! descent (CCD) inverse kinematics of Li, Yang and Li (2003), with the plain
//! CCD of Lander and Welman kept as the baseline:
//!
//! - [`skeleton`]: a tree of joints and rigid bones, joints of 1–3 rotational
//!   DOF with limits, and forward kinematics;
//! - [`ik`]: the solvers, behind one [`ik::Solver`] interface;
//! - [`config`]: loading and validating an arm (or a whole body) from TOML;
//! - [`servo`]: what the kinematics needs to know of the servos that drive
//!   each DOF (ids, models, each family's control table), the bus backends,
//!   and [`servo::Arm`], which drives them;
//! - [`motion`]: [`motion::Mover`], the safe way to move an arm (keep-out zones
//!   checked, the one choice of solver, clamped goals in one Sync Write);
//! - [`connection`]: opening the bus a config names, real or simulated.
//!
//! A quick start — load a config, open its (simulated) bus, and move:
//!
//! ```
//! use armctl::config::ArmConfig;
//! use armctl::ik::Goal;
//! use armctl::connection::{open, Where};
//! use armctl::motion::Mover;
//! use armctl::servo::Arm;
//! use glam::DVec3;
//! use std::sync::atomic::AtomicBool;
//! use std::time::Duration;
//!
//! let config = ArmConfig::load("config/arm.toml".as_ref())?;
//! // The kinematics alone: solve for a point, no bus needed.
//! let chain = config.chain()?;
//! let target = DVec3::new(0.25, 0.1, 0.2);
//! let mut solver = armctl::ik::SolverKind::Improved.build();
//! let found = solver.solve(&chain, Goal::Reach(target), &config.skeleton.home_angles(), &Default::default(), &armctl::ik::admit_any)?;
//! assert!(found.reached);
//! // Drive the simulated arm there, and follow it to the end.
//! let connection = open(&config, &Where::Simulated, None)?;
//! let arm = Arm::connect(connection.bus, config.arm_servos(), config.arm_options())?;
//! let mut mover = Mover::new(&config, arm)?;
//! mover.move_to(Goal::Reach(target))?;
//! let outcome = mover.wait(Duration::from_secs(5), &AtomicBool::new(false))?;
//! assert_eq!(outcome, armctl::servo::WaitOutcome::Arrived);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The feature `sim` (on by default) adds [`connection::simulated`], the
//! configured servos as a chain of `armctl-sim`; without it the library
//! needs no simulator. The feature `lerobot` adds `record::lerobot`,
//! recordings written as a LeRobot dataset (Parquet through the `parquet`
//! and `arrow` crates). The `armctl` command line is a package of its own
//! (`armctl-cli`), so a program built on this library compiles none of it.
//!
//! Angles are radians and lengths metres inside the library; degrees appear
//! only at the edges (config files, command line), converted by [`units`].
#![warn(missing_docs)]
#![warn(unreachable_pub)]

pub mod actuators;
pub mod calibration;
pub mod config;
pub mod connection;
pub mod export;
pub mod files;
pub mod ik;
#[cfg(feature = "urdf")]
pub mod import;
pub mod motion;
pub mod record;
pub mod render;
pub mod servo;
pub mod skeleton;
pub mod text;
pub mod units;
pub mod workspace;

/// The README's Rust example, compiled and run with the doctests.
#[cfg(all(doctest, feature = "sim"))]
#[doc = include_str!("../README.md")]
pub struct ReadmeExample;
