//! Reads every servo's state, as `armctl status` prints it: position (ticks
//! and the DOF's angle), temperature, voltage, load, torque and hardware
//! errors.
//!
//! Runs on the simulated bus; give a serial device to read a real arm:
//! `cargo run --example status -- /dev/ttyUSB0`.

use armctl::config::ArmConfig;
use armctl::connection::{open, Where};
use armctl::servo::Arm;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = ArmConfig::load("config/arm.toml".as_ref())?;
    let at = Where::device_or_simulated(std::env::args().nth(1));
    let connection = open(&config, &at, None)?;
    // `probe` checks every servo answers and is the configured model, and
    // writes nothing: reading must not change the arm.
    let mut arm = Arm::probe(connection.bus, config.arm_servos(), config.arm_options())?;
    println!("id  DOF               ticks   angle°  temp°C  volts  load  torque  errors");
    for s in arm.status()? {
        let errors = s.model.table().hardware_error_names(s.hardware_error);
        println!(
            "{:>2}  {:<16} {:>6} {:>8.2} {:>7} {:>6.1} {:>5}  {:<6}  {}",
            s.id,
            s.dof_name,
            s.position_ticks,
            // + 0.0 turns -0 into 0.
            s.position_rad.to_degrees() + 0.0,
            s.temperature_c,
            s.voltage_v,
            s.load,
            if s.torque_on { "on" } else { "off" },
            if errors.is_empty() {
                "—".to_string()
            } else {
                errors.join(", ")
            }
        );
    }
    Ok(())
}
