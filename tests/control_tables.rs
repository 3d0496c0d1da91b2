//! armctl's control table and the simulator's are separate models of the
//! same e-Manual pages; this ties them item by item, so neither can drift
//! from the other unnoticed.

use armctl::servo::registers::{self, Access, Area};
use armctl_sim::table::{self as sim, Model};

const MODELS: [Model; 10] = Model::ALL;

#[test]
fn every_item_armctl_uses_is_the_simulators_item() {
    for model in MODELS {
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
            let what = format!("{} {} at {}", model.name, ours.name, ours.address);
            assert_eq!(ours.size, theirs.size, "{what}: size");
            assert_eq!(ours.is_signed(), theirs.signed, "{what}: signedness");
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
    }
}

#[test]
fn the_models_armctl_knows_are_the_simulators() {
    for model in armctl::servo::ServoModel::ALL {
        let theirs = armctl::link::simulated::simulated_model(model)
            .unwrap_or_else(|| panic!("the simulator has no {model}"));
        assert_eq!(model.model_number(), theirs.number, "{}", model.name());
        assert_eq!(model.name(), theirs.name);
    }
}
