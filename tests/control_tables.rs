//! armctl's control table and the simulator's are separate models of the
//! same e-Manual pages; this ties them item by item, so neither can drift
//! from the other unnoticed.

use armctl::servo::dynamixel::registers;
use armctl::servo::registers::{Access, Area, Encoding, Register};
use armctl_sim::table::{self as sim, Family, Model};

/// The simulator's X-series models.
fn x_models() -> impl Iterator<Item = Model> {
    Model::ALL
        .into_iter()
        .filter(|m| m.layout.family == Family::Dynamixel)
}

/// `ours` is `theirs`: size, encoding, area, access.
fn same_item(model: &Model, ours: &Register, theirs: &sim::Item) {
    let what = format!("{} {} at {}", model.name, ours.name, ours.address);
    assert_eq!(ours.size, theirs.size, "{what}: size");
    match ours.encoding {
        Encoding::Unsigned => assert!(!theirs.signed && theirs.sign_bit.is_none(), "{what}"),
        Encoding::TwosComplement => assert!(theirs.signed, "{what}: two's complement"),
        Encoding::SignMagnitude { sign_bit } => {
            assert_eq!(theirs.sign_bit, Some(sign_bit), "{what}: sign bit")
        }
    }
    assert_eq!(
        ours.area == Area::Eeprom,
        theirs.area == sim::Area::Eeprom,
        "{what}: area"
    );
    assert_eq!(
        ours.access == Access::ReadWrite,
        theirs.access == sim::Access::Rw,
        "{what}: access"
    );
}

#[test]
fn every_feetech_item_armctl_uses_is_the_simulators_item() {
    let model = sim::STS3215;
    for ours in armctl::servo::feetech::table::ALL {
        let theirs = model
            .item_at(ours.address)
            .unwrap_or_else(|| panic!("STS3215: no item at {} ({})", ours.address, ours.name));
        same_item(&model, &ours, theirs);
    }
    // The table's items are the ones armctl reads and writes.
    let t = armctl::servo::STS_SERIES;
    for item in [
        t.model_number,
        t.id,
        t.baud_rate,
        t.homing_offset,
        t.goal_position,
        t.profile_velocity,
        t.present_position,
        t.hardware_error_status,
    ] {
        assert!(
            armctl::servo::feetech::table::ALL.contains(&item),
            "{}",
            item.name
        );
    }
}

#[test]
fn every_item_armctl_uses_is_the_simulators_item() {
    for model in x_models() {
        for ours in registers::ALL {
            // Goal Current exists only where the model senses current (it
            // has a Current Limit); armctl writes it only in current-based
            // position control, which the config allows only there.
            if ours.address == registers::GOAL_CURRENT.address && model.item_at(38).is_none() {
                continue;
            }
            let theirs = model.item_at(ours.address).unwrap_or_else(|| {
                panic!(
                    "{}: no item at {} ({})",
                    model.name, ours.address, ours.name
                )
            });
            same_item(&model, &ours, theirs);
        }
    }
}

#[test]
fn the_models_armctl_knows_are_the_simulators() {
    for model in armctl::servo::ServoModel::ALL {
        let theirs = armctl::connection::simulated::simulated_model(model)
            .unwrap_or_else(|| panic!("the simulator has no {model}"));
        assert_eq!(model.model_number(), theirs.number, "{}", model.name());
        assert_eq!(model.name(), theirs.name);
    }
}
