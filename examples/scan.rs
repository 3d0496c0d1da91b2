//! Finds every servo on a port, of either family, at each of its baud
//! rates, as `armctl scan --family all --baud all` does: Dynamixel's by
//! broadcast ping, Feetech's by pinging each id.
//!
//! `cargo run --example scan -- /dev/ttyUSB0`; with no device it scans the
//! SO-101's simulated bus.

use armctl::config::ArmConfig;
use armctl::connection::{open, Where};
use armctl::servo::{scan, Protocol, ServoBus, ServoModel};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = ArmConfig::load("config/so101.toml".as_ref())?;
    let at = Where::device_or_simulated(std::env::args().nth(1));
    let connection = open(&config, &at, None)?;
    let bauds = |p: Protocol| match at {
        // The simulated bus answers at the config's rate alone.
        Where::Simulated => vec![config.bus.baud],
        _ => p.bauds().to_vec(),
    };
    for family in Protocol::ALL {
        // The same port, asked in this family's protocol.
        let mut bus = connection.bus.speaking(family)?;
        for baud in bauds(family) {
            bus.set_baud(baud)?;
            bus.settle()?;
            let heard = scan::broadcast(&mut bus, 3)?;
            for (id, replies) in heard.found {
                for r in replies {
                    let name = ServoModel::from_model_number(r.model)
                        .map_or_else(|| format!("model {}", r.model), |m| m.name().to_string());
                    println!("{family:<9} {baud:>7} baud  id {id:>3}  {name}");
                }
            }
        }
    }
    Ok(())
}
