//! The chemical-loading protocol file in `config/protocols/` is its preset,
//! and the chemical stage's keys default and fail as documented.

use smectite_dem::protocol::spec::Protocol;

use crate::protocol_support;

#[test]
fn dw_nc_sa_mo_1600_file_equals_its_preset() {
    protocol_support::assert_file_is_preset("DW_NC_Sa_Mo_1600");
}

/// A one-stage protocol with the given `axes`, `until` and extra stage keys.
fn one_stage(axes: &str, until: &str, extra: &str) -> Protocol {
    let text = format!(
        "sample_every = 10\n[[stages]]\nname = \"chemical\"\naxes = {axes}\nuntil = {until}\nmax_steps = 100\n{extra}\n"
    );
    toml::from_str(&text).unwrap()
}

#[test]
fn chemical_stage_fields_default_and_are_validated_by_name() {
    let held = r#"[{ hold_stress = { strain_per_step = 1e-6, records = 5 } }, "fixed", "fixed"]"#;
    let settled = "[{ delta0_reached_and_kinetic_over_elastic_at_most = 1e-5 }]";
    let ok = one_stage(held, settled, "chemical = { target_delta0 = 0.251 }");
    ok.validate().unwrap();
    // α defaults to the thesis's 1e-6.
    assert_eq!(ok.stages[0].chemical.unwrap().alpha, 1e-6);
    for (axes, until, extra, field) in [
        (
            held,
            settled,
            "chemical = { target_delta0 = 0.251, alpha = 0.5 }",
            "stages[0].chemical.alpha",
        ),
        (
            held,
            settled,
            "chemical = { target_delta0 = 1.5 }",
            "stages[0].chemical.target_delta0",
        ),
        (held, settled, "", "stages[0].until[0]"),
        (
            r#"[{ hold_stress = { strain_per_step = 1e-6, records = 0 } }, "fixed", "fixed"]"#,
            "[{ steps = 10 }]",
            "",
            "stages[0].axes[0].hold_stress.records",
        ),
    ] {
        let err = one_stage(axes, until, extra)
            .validate()
            .unwrap_err()
            .to_string();
        assert!(err.contains(&format!("`{field}`")), "{field}: {err}");
    }
}
