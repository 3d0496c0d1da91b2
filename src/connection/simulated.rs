//! The configured servos as the simulated chain models them: the one place
//! that maps an arm config onto `armctl-sim`.

use crate::config::ArmConfig;
use crate::servo::ServoModel;
use armctl_sim::{Chain, Model, Servo};

/// One configured servo, as the simulator would model it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SimulatedServo {
    /// The DOF it drives (`DOF's shadow` for a doubled joint's second).
    pub dof: String,
    /// The simulator's model.
    pub model: Model,
    /// Its id.
    pub id: u8,
    /// Its shaft at the DOF's home angle, ticks (the actual position: a
    /// mirrored shadow's stands where its reversed reading is the
    /// primary's).
    pub home_ticks: i64,
    /// For a shadow: the primary's id (its Secondary ID once set up), and
    /// the Drive Mode and Operating Mode it follows with.
    pub follows: Option<(u8, u8, u8)>,
    /// Its Return Delay Time, µs: what `armctl setup` gives it.
    pub return_delay_us: u16,
}

/// The simulator's model of a servo model: the one of the same model
/// number in the same family (the simulator models the X series); `None`
/// for a model it does not model, which is then absent from the simulated
/// chain (and reported as silent, as an unplugged servo would be).
pub fn simulated_model(model: ServoModel) -> Option<Model> {
    let family = simulated_family(model.table().protocol);
    Model::by_number(model.model_number()).filter(|m| m.layout.family == family)
}

/// The simulator's family for a protocol.
pub fn simulated_family(protocol: crate::servo::Protocol) -> armctl_sim::table::Family {
    match protocol {
        crate::servo::Protocol::Dynamixel => armctl_sim::table::Family::Dynamixel,
        crate::servo::Protocol::Feetech => armctl_sim::table::Family::Feetech,
    }
}

/// Every configured servo, in DOF order, each DOF's shadow after it, the
/// gripper (open) last.
pub fn simulated_servos(config: &ArmConfig) -> Vec<SimulatedServo> {
    let mut out = Vec::new();
    for a in &config.actuators {
        let dof = config.skeleton.dof(a.dof);
        let home = a.servo.ticks_for(dof.home_rad);
        let Some(model) = simulated_model(a.servo.model) else {
            continue;
        };
        out.push(SimulatedServo {
            dof: dof.name.clone(),
            model,
            id: a.servo.id,
            home_ticks: home,
            follows: None,
            return_delay_us: a.servo.return_delay_us,
        });
        if let Some((sh, model)) = a
            .servo
            .shadow
            .and_then(|sh| simulated_model(sh.model).map(|m| (sh, m)))
        {
            out.push(SimulatedServo {
                dof: format!("{}'s shadow", dof.name),
                model,
                id: sh.id,
                // Present Position = −actual (one turn) when reversed.
                home_ticks: if sh.reversed {
                    let turn = a.servo.table().ticks_max() + 1;
                    (turn - home).rem_euclid(turn)
                } else {
                    home
                },
                // The simulator models the X series, which has every mode.
                follows: Some((
                    a.servo.id,
                    sh.drive_mode(),
                    a.servo.table().mode_value(a.servo.mode).unwrap_or(0),
                )),
                // `setup` gives a shadow its primary's.
                return_delay_us: a.servo.return_delay_us,
            });
        }
    }
    if let Some((g, model)) = config
        .gripper
        .as_ref()
        .and_then(|g| simulated_model(g.servo.spec.model).map(|m| (g, m)))
    {
        out.push(SimulatedServo {
            dof: g.servo.name.clone(),
            model,
            id: g.servo.spec.id,
            home_ticks: g.servo.open_ticks,
            follows: None,
            return_delay_us: g.servo.spec.return_delay_us,
        });
    }
    out
}

/// [`simulated_servos`] in the order `armctl setup` (and the panel's
/// set-up) asks for them: the ones that become what a factory-new servo
/// answers as last ([`crate::servo::setup::factory_last`]). A rehearsal
/// plugs them in in this order, so each is the one the step expects.
pub fn in_setup_order(config: &ArmConfig) -> Vec<SimulatedServo> {
    let order: Vec<u8> = crate::servo::setup::factory_last(config.setup_targets())
        .iter()
        .map(|t| t.id)
        .collect();
    let mut servos = simulated_servos(config);
    servos.sort_by_key(|s| {
        order
            .iter()
            .position(|&id| id == s.id)
            .unwrap_or(order.len())
    });
    servos
}

/// The chain the config describes, every servo set up as `armctl setup`
/// leaves it (its id, at `baud`, its Return Delay Time) and standing at its
/// home pose; a doubled joint's shadow set up to follow
/// its primary (Secondary ID, Drive Mode's reverse bit when mirrored, the
/// primary's Operating Mode). Wire timing is off; turn it on with
/// [`Chain::set_wire_timing`].
pub fn simulated_chain(config: &ArmConfig, baud: u32) -> Chain {
    let mut chain = Chain::for_family(simulated_family(config.bus.family));
    for s in simulated_servos(config) {
        let mut servo = Servo::new(s.model, s.id, baud, s.home_ticks);
        let layout = s.model.layout;
        servo.poke(layout.return_delay_time, i64::from(s.return_delay_us / 2));
        if let (Some((primary, drive_mode, operating_mode)), Some(secondary), Some(drive)) =
            (s.follows, layout.secondary_id, layout.drive_mode)
        {
            servo.poke(secondary, i64::from(primary));
            servo.poke(drive, i64::from(drive_mode));
            servo.poke(layout.operating_mode, i64::from(operating_mode));
        }
        chain.attach(servo);
    }
    chain
}
