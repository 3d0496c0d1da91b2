//! The configured servos as the simulated chain models them: the one place
//! that maps an arm config onto `armctl-sim`.

use crate::config::ArmConfig;
use crate::servo::ServoModel;
use armctl_sim::table::{
    XC330_M288, XC430_W150, XC430_W240, XH430_W350, XL330_M077, XL330_M288, XL430_W250, XM430_W210,
    XM430_W350, XM540_W270,
};
use armctl_sim::{Chain, Model, Servo};

/// One configured servo, as the simulator would model it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SimulatedServo {
    /// The DOF it drives.
    pub dof: String,
    /// The simulator's model.
    pub model: Model,
    /// Its id.
    pub id: u8,
    /// Its shaft at the DOF's home angle, ticks.
    pub home_ticks: i64,
}

/// The simulator's control table for a model.
pub fn simulated_model(model: ServoModel) -> Model {
    match model {
        ServoModel::Xl430W250 => XL430_W250,
        ServoModel::Xm430W350 => XM430_W350,
        ServoModel::Xc330M288 => XC330_M288,
        ServoModel::Xm540W270 => XM540_W270,
        ServoModel::Xm430W210 => XM430_W210,
        ServoModel::Xh430W350 => XH430_W350,
        ServoModel::Xc430W150 => XC430_W150,
        ServoModel::Xc430W240 => XC430_W240,
        ServoModel::Xl330M288 => XL330_M288,
        ServoModel::Xl330M077 => XL330_M077,
    }
}

/// Every configured servo, in DOF order.
pub fn simulated_servos(config: &ArmConfig) -> Vec<SimulatedServo> {
    config
        .actuators
        .iter()
        .map(|a| {
            let dof = config.skeleton.dof(a.dof);
            SimulatedServo {
                dof: dof.name.clone(),
                model: simulated_model(a.servo.model),
                id: a.servo.id,
                home_ticks: a.servo.ticks_for(dof.home_rad),
            }
        })
        .collect()
}

/// The chain the config describes, every servo set up (its id, at `baud`)
/// and standing at its home pose. Wire timing is off; turn it on with
/// [`Chain::set_wire_timing`].
pub fn simulated_chain(config: &ArmConfig, baud: u32) -> Chain {
    let mut chain = Chain::new();
    for s in simulated_servos(config) {
        chain.attach(Servo::new(s.model, s.id, baud, s.home_ticks));
    }
    chain
}
