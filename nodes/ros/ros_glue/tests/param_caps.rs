//! Parameter services refuse values beyond their size limits with a failed result naming
//! the parameter and the limit, and change nothing: a 10 MB string from Eclipse Cyclone DDS
//! (PyPI `cyclonedds`, `tests/python/cyclone_peer.py`; run `tests/python/setup.sh` first)
//! through `set_parameters`, 2000 parameters in one request, and a 10^7-element array
//! through the store the services use (`Params::set`, `Params::set_atomically`).

mod common;

use common::{Peer, WAIT, node};
use ros_glue::{
    ParamValue,
    param_services::MAX_PARAMETERS_PER_REQUEST,
    params::{MAX_ARRAY_LEN, MAX_STRING_BYTES},
    private_domain_id,
};
use serde_json::{Value, json};

const DOMAIN_BASE: u16 = 120;

/// One `set_parameters` call from the Cyclone peer; the request is passed as a file (10 MB
/// does not fit in argv).
fn cyclone_set(domain: u16, request: &Value) -> Value {
    let file = tempfile::NamedTempFile::new().expect("temp file");
    std::fs::write(file.path(), request.to_string()).expect("write");
    let arg = format!("@{}", file.path().display());
    let mut peer = Peer::spawn(
        domain,
        &[
            "--timeout",
            "60",
            "call",
            "/tunable/set_parameters",
            "rcl_interfaces/srv/SetParameters",
            &arg,
            "--resend-s",
            "10",
        ],
    );
    peer.wait_ready(WAIT);
    peer.next_json(std::time::Duration::from_secs(60))["response"]["results"].clone()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_10_mb_string_or_too_many_parameters_from_cyclone_are_refused_and_nothing_changes() {
    let domain = private_domain_id(DOMAIN_BASE);
    let n = node("tunable", domain, &[]);
    let label: String = n
        .params()
        .declare("label", "walk".to_string(), "a writable string")
        .get()
        .expect("declare");
    assert_eq!(label, "walk");
    n.params().check_all_used().expect("declared");

    let big = "x".repeat(10 << 20);
    let results = tokio::task::spawn_blocking(move || {
        cyclone_set(
            domain,
            &json!({"parameters": [{"name": "label", "value": {"type": 4, "string_value": big}}]}),
        )
    })
    .await
    .expect("peer");
    assert_eq!(results[0]["successful"], json!(false), "{results}");
    let reason = results[0]["reason"].as_str().expect("reason");
    assert!(
        reason.contains("label")
            && reason.contains("10485760 bytes")
            && reason.contains(&format!("limit {MAX_STRING_BYTES}")),
        "{reason}"
    );
    assert_eq!(n.params().get::<String>("label").expect("get"), "walk");

    // 2000 parameters in one request: one failed result naming the limit, nothing set.
    let many: Vec<Value> = (0..2000)
        .map(|_| json!({"name": "label", "value": {"type": 4, "string_value": "run"}}))
        .collect();
    let results =
        tokio::task::spawn_blocking(move || cyclone_set(domain, &json!({ "parameters": many })))
            .await
            .expect("peer");
    assert_eq!(results.as_array().map(Vec::len), Some(1), "{results}");
    assert_eq!(results[0]["successful"], json!(false));
    let reason = results[0]["reason"].as_str().expect("reason");
    assert!(
        reason.contains(&format!("limit {MAX_PARAMETERS_PER_REQUEST}")),
        "{reason}"
    );
    assert_eq!(n.params().get::<String>("label").expect("get"), "walk");

    // A value within the limits is still set.
    let results = tokio::task::spawn_blocking(move || {
        cyclone_set(
            domain,
            &json!({"parameters": [{"name": "label", "value": {"type": 4, "string_value": "trot"}}]}),
        )
    })
    .await
    .expect("peer");
    assert_eq!(results[0]["successful"], json!(true), "{results}");
    assert_eq!(n.params().get::<String>("label").expect("get"), "trot");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_10_million_element_array_is_refused_by_the_store_and_nothing_changes() {
    let domain = private_domain_id(DOMAIN_BASE);
    let n = node("arrays", domain, &[]);
    let gains: Vec<f64> = n
        .params()
        .declare("gains", vec![1.0, 2.0], "a writable double array")
        .get()
        .expect("declare");
    assert_eq!(gains, [1.0, 2.0]);
    let names: Vec<String> = n
        .params()
        .declare("names", vec!["a".to_string()], "a writable string array")
        .get()
        .expect("declare");
    assert_eq!(names, ["a"]);
    let huge = ParamValue::DoubleArray(vec![0.5; 10_000_000]);
    let e = n.params().set("gains", huge.clone()).expect_err("refused");
    assert!(
        e.contains("gains")
            && e.contains("10000000 elements")
            && e.contains(&format!("limit {MAX_ARRAY_LEN}")),
        "{e}"
    );
    let e = n
        .params()
        .set_atomically(vec![
            ("gains".into(), ParamValue::DoubleArray(vec![3.0])),
            (
                "names".into(),
                ParamValue::StringArray(vec!["b".repeat(MAX_STRING_BYTES + 1)]),
            ),
        ])
        .expect_err("refused");
    assert!(e.contains("names") && e.contains("string element"), "{e}");
    // An undeclared 10 MB name is not echoed back whole.
    let e = n
        .params()
        .set(&"n".repeat(10 << 20), ParamValue::Integer(1))
        .expect_err("refused");
    assert!(e.len() < 200 && e.contains("10485760 bytes"), "{e}");
    assert_eq!(
        n.params().get::<Vec<f64>>("gains").expect("get"),
        [1.0, 2.0]
    );
    assert_eq!(n.params().get::<Vec<String>>("names").expect("get"), ["a"]);
    // At the limit: accepted.
    n.params()
        .set("gains", ParamValue::DoubleArray(vec![0.25; MAX_ARRAY_LEN]))
        .expect("at the limit");
}
