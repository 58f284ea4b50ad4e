//! The protocol files shipped in `config/protocols/` are the presets.

use crate::protocol_support;

#[test]
fn febex_water_file_equals_its_preset() {
    protocol_support::assert_file_is_preset("febex-water");
}
