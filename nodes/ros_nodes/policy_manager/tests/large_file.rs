//! A 50 MB file dropped in the policy library while the node runs: the library is scanned
//! on the request path (before every request), and such a file used to delay that request
//! by 4-5 s while it was read and parsed. Now its size refuses it unread
//! (`Policy::load`, `cpg_rbf::policy::limits::MAX_FILE_BYTES`). Measured over real DDS
//! (loopback, a private domain): `swap_policy` round trips before the drop, the first one
//! after it (the scan that meets the file) and the following ones; run with
//! `-- --nocapture` for the figures.

mod common;

use sample_stats::median;
use std::io::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

use common::*;
use cpg_rbf::Policy;
use cpg_rbf_msgs::srv::{SwapPolicy, SwapPolicyRequest};
use ros_glue::{RosNode, private_domain_id, ros2_client::Client};

const DOMAIN_BASE: u16 = 60;

/// morf_indirect and morf_d_semi_indirect.
fn library(dir: &Path) {
    save_library(dir, &LIBRARY[..2]);
}

/// One swap round trip (s); the swap must succeed.
async fn swap_s(
    node: &RosNode,
    client: &Client<SwapPolicyRequest, cpg_rbf_msgs::srv::SwapPolicyResponse>,
    name: &str,
) -> f64 {
    let t0 = Instant::now();
    let r = call::<SwapPolicy>(node, client, SwapPolicyRequest { name: name.into() }).await;
    let s = t0.elapsed().as_secs_f64();
    assert!(r.success && r.active_policy == name, "{r:?}");
    s
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_50_mb_file_in_the_library_does_not_delay_a_request() {
    let domain = private_domain_id(DOMAIN_BASE);
    let dir = tempfile::tempdir().unwrap();
    library(dir.path());
    let mut client_node = node("client", domain, &[]);
    let client = client_node
        .client::<SwapPolicy>("/policy_manager/swap_policy")
        .unwrap();
    let mut mgr = start_manager(
        domain,
        &["-p", &format!("policy_dir:={}", dir.path().display())],
    );
    mgr.assert_running().await;
    let names = ["morf_d_semi_indirect", "morf_indirect"];
    // Warm up (discovery, first scans), then the baseline.
    for name in names {
        swap_s(&client_node, &client, name).await;
    }
    let mut before = Vec::new();
    for i in 0..15 {
        before.push(swap_s(&client_node, &client, names[i % 2]).await);
    }
    // 50 MB of YAML-looking text (a list of numbers: what a policy file looks like to a
    // parser), written to a hidden name and renamed in, as a copy would leave it.
    let hidden = dir.path().join(".huge.yaml.part");
    {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&hidden).unwrap());
        let line = "  - 0.0123456789012345\n";
        f.write_all(b"version: 1\nrobot: morf\nweights:\n").unwrap();
        for _ in 0..(50 * 1024 * 1024 / line.len()) {
            f.write_all(line.as_bytes()).unwrap();
        }
        f.flush().unwrap();
    }
    let huge = dir.path().join("huge.yaml");
    std::fs::rename(&hidden, &huge).unwrap();
    assert!(std::fs::metadata(&huge).unwrap().len() >= 50 * 1000 * 1000);
    let first = swap_s(&client_node, &client, names[1]).await;
    let mut after = Vec::new();
    for i in 0..15 {
        after.push(swap_s(&client_node, &client, names[i % 2]).await);
    }
    // What parsing it would have cost, for comparison (the old request path read it).
    let t0 = Instant::now();
    let text = std::fs::read_to_string(&huge).unwrap();
    let parse = Policy::from_yaml(&text, &huge);
    let parse_s = t0.elapsed().as_secs_f64();
    assert!(parse.is_err());
    // And the reader's answer to it now: refused by its size, naming the file and limit.
    let t0 = Instant::now();
    let e = Policy::load(&huge).unwrap_err().to_string();
    let refuse_s = t0.elapsed().as_secs_f64();
    assert!(
        e.contains("huge.yaml") && e.contains("more than the limit 1048576 bytes"),
        "{e}"
    );
    let (b, a) = (median(&before), median(&after));
    eprintln!(
        "swap_policy round trip: median {:.1} ms before the 50 MB file, {:.1} ms for the \
         first request after it (its scan met the file: +{:.1} ms), median {:.1} ms after \
         (ratio {:.2}); Policy::load refuses it in {:.3} ms; reading and parsing it would \
         take {:.0} ms",
        b * 1e3,
        first * 1e3,
        (first - b) * 1e3,
        a * 1e3,
        a / b,
        refuse_s * 1e3,
        parse_s * 1e3,
    );
    // The 4-5 s of before would fail this by far; 200 ms of margin for a loaded machine
    // (a round trip alone varies by tens of ms here).
    assert!(
        first < b + 0.2,
        "the request that met the file took {:.0} ms (baseline {:.0} ms)",
        first * 1e3,
        b * 1e3
    );
    assert!(refuse_s < Duration::from_millis(50).as_secs_f64());
    mgr.assert_running().await;
    drop(client_node);
}
