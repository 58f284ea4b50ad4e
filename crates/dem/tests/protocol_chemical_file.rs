//! The chemical-loading protocol file in `config/protocols/` is its preset.

use smectite_dem::protocol::presets::preset;
use smectite_dem::protocol::spec::Protocol;

#[test]
fn dw_nc_sa_mo_1600_file_equals_its_preset() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/protocols/DW_NC_Sa_Mo_1600.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let file: Protocol = toml::from_str(&text).unwrap();
    file.validate().unwrap();
    assert_eq!(file, preset("DW_NC_Sa_Mo_1600").unwrap().protocol);
}
