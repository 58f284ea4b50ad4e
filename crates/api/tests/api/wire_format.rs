//! The JSON spelling of the contract, as the worker and the server rely on it.

use smectite_api::{
    CreateCampaign, ExtendCampaign, LeaseRef, LeaseRequest, LeaseResponse, ModelSpec, ResultStatus,
    SampleRecord, SampleView,
};

#[test]
fn model_kinds_are_tagged_by_kind() {
    let synthetic: ModelSpec = serde_json::from_str(r#"{"kind":"synthetic"}"#).unwrap();
    assert_eq!(synthetic, ModelSpec::Synthetic {});
    let command: ModelSpec = serde_json::from_str(
        r#"{"kind":"command","program":"sim","args":["--k1","{k1}","--out","{out}"],
            "x_column":"sigma_zz_pa","y_column":"e"}"#,
    )
    .unwrap();
    match command {
        ModelSpec::Command {
            program,
            args,
            timeout_s,
            ..
        } => {
            assert_eq!(program, "sim");
            assert_eq!(args.len(), 4);
            assert_eq!(timeout_s, 600, "timeout_s defaults to 600 s");
        }
        other => panic!("expected a command model, got {other:?}"),
    }
}

#[test]
fn unknown_fields_and_kinds_are_rejected() {
    let err = serde_json::from_str::<ModelSpec>(r#"{"kind":"lammps"}"#).unwrap_err();
    assert!(err.to_string().contains("lammps"), "{err}");
    let err = serde_json::from_str::<ModelSpec>(r#"{"kind":"synthetic","extra":1}"#).unwrap_err();
    assert!(err.to_string().contains("extra"), "{err}");
}

#[test]
fn campaign_defaults_fill_in() {
    let c: CreateCampaign = serde_json::from_str(
        r#"{"name":"c","model":{"kind":"synthetic"},
            "parameters":[{"name":"k1","lo":1,"hi":2}],
            "target":{"x":[1],"y":[2]},"seed":7}"#,
    )
    .unwrap();
    assert_eq!(c.max_attempts, 3);
    assert_eq!(c.lease_seconds, 300.0);
    assert!(c.fixed.is_empty());
    assert_eq!(c.filter.samples_per_iteration, None);
}

#[test]
fn statuses_are_snake_case_strings() {
    assert_eq!(
        serde_json::to_string(&ResultStatus::Duplicate).unwrap(),
        r#""duplicate""#
    );
    let empty: LeaseResponse = serde_json::from_str(r#"{"jobs":[],"retry_after_s":2.0}"#).unwrap();
    assert!(empty.jobs.is_empty());
}

#[test]
fn a_sample_is_one_flat_object_with_its_weight() {
    let view = SampleView {
        record: SampleRecord {
            job_id: 3,
            index: 1,
            state: "done".into(),
            parameters: [("k1".to_string(), 400.0)].into(),
            seed: u64::MAX,
            attempts: 1,
            failures: 0,
            lease_expiries: 0,
            last_error: None,
            worker_id: Some(2),
            worker_name: Some("w0".into()),
        },
        weight: Some(0.25),
        target: Some("water".into()),
    };
    let json = serde_json::to_value(&view).unwrap();
    let keys: Vec<&str> = json
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    let expected = [
        "attempts",
        "failures",
        "index",
        "job_id",
        "last_error",
        "lease_expiries",
        "parameters",
        "seed",
        "state",
        "target",
        "weight",
        "worker_id",
        "worker_name",
    ];
    assert_eq!(keys, expected, "no nested record object");
    assert_eq!(
        (&json["job_id"], &json["weight"]),
        (&3.into(), &0.25.into())
    );
    assert_eq!(serde_json::from_value::<SampleView>(json).unwrap(), view);
}

/// JSON Schema counts `243.0` as an integer, so integer request fields take a
/// whole-number float as the integer; a fraction, a value out of the field's
/// range or one too large for a float to hold exactly is refused, naming why.
#[test]
fn integer_fields_take_whole_number_floats_and_refuse_fractions() {
    let e: ExtendCampaign = serde_json::from_str(r#"{"iterations": 243.0}"#).unwrap();
    assert_eq!(e.iterations, 243);
    let e: ExtendCampaign = serde_json::from_str(r#"{"iterations": 243}"#).unwrap();
    assert_eq!(e.iterations, 243);
    let l: LeaseRef = serde_json::from_str(r#"{"worker_id": -7.0, "attempt": 2.0}"#).unwrap();
    assert_eq!((l.worker_id, l.attempt), (-7, 2));
    let r: LeaseRequest = serde_json::from_str(r#"{"worker_id": 1, "max_jobs": 4.0}"#).unwrap();
    assert_eq!(r.max_jobs, 4);

    let err = serde_json::from_str::<ExtendCampaign>(r#"{"iterations": 243.5}"#)
        .unwrap_err()
        .to_string();
    assert!(err.contains("243.5 is not a whole number"), "{err}");
    // u32 cannot hold a negative count.
    let err = serde_json::from_str::<ExtendCampaign>(r#"{"iterations": -1.0}"#)
        .unwrap_err()
        .to_string();
    assert!(err.contains("out of this field's range"), "{err}");
    // 2^60 as a float is past the exactly-representable integers.
    let err =
        serde_json::from_str::<LeaseRef>(r#"{"worker_id": 1.152921504606847e18, "attempt": 1}"#)
            .unwrap_err()
            .to_string();
    assert!(err.contains("not a whole number"), "{err}");
    assert!(serde_json::from_str::<LeaseRef>(r#"{"worker_id": "1", "attempt": 1}"#).is_err());
}
