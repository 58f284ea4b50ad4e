//! The contact-law table by species pair and cluster membership, and the
//! laws' file format.

use smectite_dem::contact::{
    ContactLaw, ContactLaws, Damping, HystereticNormal, HystereticParams, LawError, LinearNormal,
    NormalLaw, PairLaw, RollingResistance, SlidingFriction, SpringRotation,
};

fn linear(k: f64) -> ContactLaw {
    ContactLaw::new(LinearNormal::new(k, Damping::Absolute(0.1)).unwrap())
}

fn hysteretic(phi: f64) -> ContactLaw {
    ContactLaw::new(
        HystereticNormal::new(HystereticParams {
            k1: 1e3,
            k2_max: 5e3,
            kc: 1e3,
            penetration_depth_max: phi,
            damping: Damping::PerEffectiveMass(50.0),
            constant_unloading_stiffness: false,
        })
        .unwrap(),
    )
    .with_sliding(SlidingFriction::new(300.0, Damping::NONE, 0.5).unwrap())
    .with_rolling(RollingResistance::new(300.0, Damping::Absolute(0.01), 0.3).unwrap())
}

fn pair(a: u16, b: u16, inter: ContactLaw, intra: Option<ContactLaw>) -> PairLaw {
    PairLaw {
        species: [a, b],
        inter_cluster: inter,
        intra_cluster: intra,
    }
}

fn two_species() -> ContactLaws {
    ContactLaws::from_pairs(vec![
        pair(0, 0, linear(1.0), Some(hysteretic(0.1))),
        pair(1, 0, linear(2.0), None),
        pair(1, 1, linear(3.0), Some(hysteretic(0.2))),
    ])
    .unwrap()
}

fn phi(law: &ContactLaw) -> Option<f64> {
    match law.normal {
        NormalLaw::Hysteretic(h) => Some(h.params().penetration_depth_max),
        NormalLaw::Linear(_) | NormalLaw::Hertz(_) => None,
    }
}

#[test]
fn lookup_is_symmetric_and_separates_intra_from_inter_cluster() {
    let laws = two_species();
    assert_eq!(laws.species_count(), 2);
    assert_eq!(laws.law(0, 1, false), laws.law(1, 0, false));
    assert_eq!(*laws.law(0, 1, false), linear(2.0));
    // An intra-cluster law that is not given is the inter-cluster one.
    assert_eq!(*laws.law(1, 0, true), linear(2.0));
    assert_eq!(*laws.law(0, 0, false), linear(1.0));
    assert_eq!(*laws.law(0, 0, true), hysteretic(0.1));
    assert_eq!(*laws.law(1, 1, true), hysteretic(0.2));
    let one = ContactLaws::clustered(linear(1.0), hysteretic(0.1));
    assert_eq!(
        (*one.law(0, 0, false), *one.law(0, 0, true)),
        (linear(1.0), hysteretic(0.1))
    );
}

#[test]
fn every_pair_exactly_once() {
    let missing = ContactLaws::from_pairs(vec![
        pair(0, 0, linear(1.0), None),
        pair(1, 1, linear(1.0), None),
    ]);
    assert_eq!(
        missing.unwrap_err(),
        LawError::MissingPair { species: [0, 1] }
    );
    let twice = ContactLaws::from_pairs(vec![
        pair(0, 0, linear(1.0), None),
        pair(0, 1, linear(1.0), None),
        pair(1, 0, linear(1.0), None),
        pair(1, 1, linear(1.0), None),
    ]);
    assert_eq!(
        twice.unwrap_err(),
        LawError::DuplicatePair { species: [0, 1] }
    );
    assert!(ContactLaws::from_pairs(Vec::new()).is_err());
}

#[test]
#[should_panic(expected = "species pair (2, 0) is unknown")]
fn unknown_species_is_named() {
    two_species().law(2, 0, false);
}

#[test]
fn laws_are_mutable_at_run_time() {
    let mut laws = two_species();
    *laws.law_mut(1, 0, false) = linear(7.0);
    assert_eq!(*laws.law(0, 1, false), linear(7.0));
    assert_eq!(*laws.law(0, 1, true), linear(2.0));

    // The chemical-loading ramp needs every intra-cluster law hysteretic;
    // here the (0, 1) intra law is linear, so nothing changes.
    let before = laws.clone();
    assert_eq!(
        laws.set_intra_cluster_penetration_depth_max(0.05),
        Err(LawError::NotHysteretic)
    );
    assert_eq!(laws, before);

    let mut clustered = ContactLaws::clustered(linear(1.0), hysteretic(0.1));
    clustered
        .set_intra_cluster_penetration_depth_max(0.05)
        .unwrap();
    assert_eq!(phi(clustered.law(0, 0, true)), Some(0.05));
    assert_eq!(*clustered.law(0, 0, false), linear(1.0));
    assert!(
        clustered
            .set_intra_cluster_penetration_depth_max(2.0)
            .is_err()
    );
    assert_eq!(phi(clustered.law(0, 0, true)), Some(0.05));

    let keys: Vec<_> = laws
        .iter_mut()
        .map(|(pair, intra, _)| (pair, intra))
        .collect();
    assert_eq!(
        keys,
        [
            ([0, 0], false),
            ([0, 0], true),
            ([0, 1], false),
            ([0, 1], true),
            ([1, 1], false),
            ([1, 1], true)
        ]
    );
}

#[test]
fn table_round_trips_through_json() {
    let laws = two_species();
    let text = serde_json::to_string(&laws).unwrap();
    let back: ContactLaws = serde_json::from_str(&text).unwrap();
    assert_eq!(back, laws);
    let law = hysteretic(0.3).with_spring_rotation(SpringRotation::Projection);
    let back: ContactLaw = serde_json::from_str(&serde_json::to_string(&law).unwrap()).unwrap();
    assert_eq!(back, law);
}

#[test]
fn files_are_validated_with_the_parameter_named() {
    let law: ContactLaw = serde_json::from_str(
        r#"{"normal": {"type": "linear", "stiffness": 1000.0, "damping": {"per_effective_mass": 3.7e6}},
            "sliding": {"stiffness": 500.0, "friction": 0.3},
            "spring_rotation": "projection"}"#,
    )
    .unwrap();
    assert_eq!(law.spring_rotation, SpringRotation::Projection);
    assert_eq!(law.sliding.unwrap().params().static_friction, None);
    assert!(law.rolling.is_none());

    // The example of the module documentation.
    let documented: ContactLaw = serde_json::from_str(
        r#"{"normal": {"type": "hysteretic", "k1": 1e3, "k2_max": 5e3, "kc": 1e3,
                       "penetration_depth_max": 0.1, "damping": {"absolute": 0.02}},
            "sliding": {"stiffness": 286.0, "friction": 0.5},
            "rolling": {"stiffness": 286.0, "friction": 0.3},
            "spring_rotation": "first_order"}"#,
    )
    .unwrap();
    assert_eq!(phi(&documented), Some(0.1));
    assert!(documented.rolling.is_some());

    let bad = r#"[{"species": [0, 0], "inter_cluster": {"normal":
        {"type": "hysteretic", "k1": -1.0, "k2_max": 5.0, "kc": 1.0, "penetration_depth_max": 0.1}}}]"#;
    let err = serde_json::from_str::<ContactLaws>(bad)
        .unwrap_err()
        .to_string();
    assert!(err.contains("normal.k1") && err.contains("> 0"), "{err}");
    let typo = r#"{"normal": {"type": "linear", "stifness": 1.0}}"#;
    assert!(serde_json::from_str::<ContactLaw>(typo).is_err());
}
