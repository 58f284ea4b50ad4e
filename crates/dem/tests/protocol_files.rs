//! The protocol files shipped in `config/protocols/` are the presets.

use smectite_dem::protocol::presets::preset;
use smectite_dem::protocol::spec::Protocol;

#[test]
fn febex_water_file_equals_its_preset() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/protocols/febex-water.toml"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let file: Protocol = toml::from_str(&text).unwrap();
    file.validate().unwrap();
    assert_eq!(file, preset("febex-water").unwrap().protocol);
}
