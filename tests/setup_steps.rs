//! First set-up, one step, through the real dynamixel2 backend over a pty
//! pair to a simulated factory-new servo: a step that is stopped while it
//! looks writes nothing; one left to run gives the servo its id and baud.

use armctl::config::ArmConfig;
use armctl::connection::simulated::{simulated_family, simulated_model};
use armctl::servo::setup::{setup_one_watched, SetupError};
use armctl::servo::Dynamixel2Bus;
use armctl_sim::serve::{Clock, Server};
use armctl_sim::{Chain, Servo};
use std::ops::ControlFlow;

const BAUDS: [u32; 2] = [57_600, 1_000_000];

fn desk_arm() -> ArmConfig {
    ArmConfig::load(std::path::Path::new("config/arm.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// A chain with one factory-new servo of the model `config`'s first DOF
/// wants, and a bus to it at the factory baud.
fn one_factory_servo(config: &ArmConfig) -> (Dynamixel2Bus, Server) {
    let target = &config.setup_targets()[0];
    let model = simulated_model(target.model).unwrap_or_else(|| panic!("simulated model"));
    let mut chain = Chain::for_family(simulated_family(config.bus.family));
    chain.attach(Servo::factory(model, 0));
    let (port, server) = Server::pair(chain, Clock::RealTime).unwrap_or_else(|e| panic!("{e}"));
    let bus = Dynamixel2Bus::from_port(port, BAUDS[0]).unwrap_or_else(|e| panic!("{e}"));
    (bus, server)
}

#[test]
fn a_step_stopped_while_it_looks_writes_nothing() {
    let config = desk_arm();
    let target = &config.setup_targets()[0];
    let (mut bus, server) = one_factory_servo(&config);
    let mut looked_at = Vec::new();
    // Stopped before the second baud is scanned (as Ctrl-C on the panel).
    let mut watch = |baud: u32| {
        looked_at.push(baud);
        if looked_at.len() == 2 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let result = setup_one_watched(&mut bus, target, &[], &BAUDS, &mut watch);
    assert_eq!(looked_at, BAUDS);
    assert!(
        matches!(&result, Err(SetupError::Stopped { dof }) if *dof == target.dof),
        "{result:?}"
    );
    let chain = server.chain();
    let servo = &chain.servos()[0];
    assert_eq!((servo.id(), servo.baud()), (1, 57_600), "still factory-new");
}

#[test]
fn a_step_left_to_run_sets_the_servo_up_and_is_told_each_baud() {
    let config = desk_arm();
    let target = &config.setup_targets()[0];
    let (mut bus, server) = one_factory_servo(&config);
    let mut looked_at = Vec::new();
    let report = setup_one_watched(&mut bus, target, &[], &BAUDS, &mut |baud| {
        looked_at.push(baud);
        ControlFlow::Continue(())
    })
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(looked_at, BAUDS);
    assert_eq!((report.found.id, report.found.baud), (1, 57_600));
    let chain = server.chain();
    let servo = &chain.servos()[0];
    assert_eq!((servo.id(), servo.baud()), (target.id, target.baud));
}
