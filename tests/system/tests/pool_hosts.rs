//! The pool across hosts: three network namespaces the test makes itself (h1, h2, h3 on
//! 10.77.0.1-3/24, each a veth into a bridge in a fourth namespace). The bridge floods no
//! multicast (`mcast_snooping 0`, every port `mcast_flood off`), so DDS discovery works
//! only through the unicast peer lists: the trainer (`pibb_trainer` in h1) is given
//! `-p dds_peers:=[10.77.0.2,10.77.0.3]`, each `episode_worker` (h2, h3)
//! `CPG_RBF_DDS_PEERS=10.77.0.1`. Every run ends byte-identical to the same experiment
//! trained in-process; a worker SIGKILLed mid-run leaves the run to the other one, with the
//! same result. No host sends or receives one multicast packet (the namespaces' IPv4
//! `OutMcastPkts` / `InMcastPkts` stay 0); the bytes each host's veth carried per episode
//! are printed. The control: the same nodes without peer lists multicast their discovery,
//! which the bridge drops, and find nobody.
//!
//! Needs root and iproute2 (`ip netns add`): without them the tests say SKIPPED and return,
//! unless `CPG_RBF_REQUIRE_NETNS=1` (set by `.ci/run` once it has made a namespace there),
//! where that is a failure. The namespaces go when the test ends, panic or
//! not (a drop guard).

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::NodeProcess;
use common::pool::{self, PoolFolder};

/// Hosts h1..=h`n` and their bridge, deleted on drop.
struct Hosts {
    prefix: String,
    n: usize,
}

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("ip: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

fn run_in(ns: &str, cmd: &[&str]) -> Result<String, String> {
    let out = Command::new("ip")
        .args(["netns", "exec", ns])
        .args(cmd)
        .output()
        .map_err(|e| format!("ip netns exec: {e}"))?;
    if out.status.success() {
        Ok(String::from_utf8_lossy(&out.stdout).into_owned())
    } else {
        Err(format!(
            "in {ns}: {}: {}",
            cmd.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

/// One host's traffic on its veth (`/proc/net/dev`) and its IPv4 multicast packets
/// (`/proc/net/netstat`, `IpExt`).
#[derive(Debug, Clone, Copy, Default)]
struct Traffic {
    rx_bytes: u64,
    tx_bytes: u64,
    rx_packets: u64,
    tx_packets: u64,
    in_mcast: u64,
    out_mcast: u64,
}

impl std::ops::Sub for Traffic {
    type Output = Traffic;
    fn sub(self, o: Traffic) -> Traffic {
        Traffic {
            rx_bytes: self.rx_bytes - o.rx_bytes,
            tx_bytes: self.tx_bytes - o.tx_bytes,
            rx_packets: self.rx_packets - o.rx_packets,
            tx_packets: self.tx_packets - o.tx_packets,
            in_mcast: self.in_mcast - o.in_mcast,
            out_mcast: self.out_mcast - o.out_mcast,
        }
    }
}

impl Hosts {
    /// Makes the hosts, or says why it cannot (not root, no `ip`).
    fn make(tag: &str, n: usize) -> Result<Hosts, String> {
        let prefix = format!("cpg{}{tag}", std::process::id() % 100_000);
        // The guard exists before the first namespace, so a failure half-way cleans up.
        let hosts = Hosts { prefix, n };
        ip(&["netns", "add", &hosts.bridge()])?;
        let br = hosts.bridge();
        ip(&[
            "-n",
            &br,
            "link",
            "add",
            "br0",
            "type",
            "bridge",
            "mcast_snooping",
            "0",
        ])?;
        for i in 1..=n {
            let ns = hosts.ns(i);
            let port = format!("p{i}");
            ip(&["netns", "add", &ns])?;
            // No IPv6 (its neighbour discovery is multicast; the counters stay DDS's).
            for scope in ["all", "default"] {
                run_in(
                    &ns,
                    &[
                        "sh",
                        "-c",
                        &format!("echo 1 > /proc/sys/net/ipv6/conf/{scope}/disable_ipv6"),
                    ],
                )?;
            }
            ip(&[
                "link", "add", "eth0", "netns", &ns, "type", "veth", "peer", "name", &port,
                "netns", &br,
            ])?;
            ip(&["-n", &br, "link", "set", &port, "master", "br0"])?;
            let out = Command::new("bridge")
                .args(["-n", &br, "link", "set", "dev", &port, "mcast_flood", "off"])
                .output()
                .map_err(|e| format!("bridge: {e}"))?;
            if !out.status.success() {
                return Err(format!(
                    "bridge link set mcast_flood off: {}",
                    String::from_utf8_lossy(&out.stderr)
                ));
            }
            ip(&["-n", &br, "link", "set", &port, "up"])?;
            ip(&[
                "-n",
                &ns,
                "addr",
                "add",
                &format!("{}/24", Hosts::addr(i)),
                "dev",
                "eth0",
            ])?;
            ip(&["-n", &ns, "link", "set", "eth0", "up"])?;
            ip(&["-n", &ns, "link", "set", "lo", "up"])?;
        }
        ip(&["-n", &br, "link", "set", "br0", "up"])?;
        Ok(hosts)
    }

    fn bridge(&self) -> String {
        format!("{}br", self.prefix)
    }

    fn ns(&self, i: usize) -> String {
        format!("{}h{i}", self.prefix)
    }

    fn addr(i: usize) -> String {
        format!("10.77.0.{i}")
    }

    fn traffic(&self, i: usize) -> Traffic {
        let ns = self.ns(i);
        let dev = run_in(&ns, &["cat", "/proc/net/dev"]).unwrap();
        let eth0: Vec<u64> = dev
            .lines()
            .find_map(|l| l.trim().strip_prefix("eth0:"))
            .expect("eth0 in /proc/net/dev")
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        let netstat = run_in(&ns, &["cat", "/proc/net/netstat"]).unwrap();
        let mut ipext = netstat.lines().filter(|l| l.starts_with("IpExt:"));
        let (names, values) = (ipext.next().unwrap(), ipext.next().unwrap());
        let field = |name: &str| -> u64 {
            let k = names.split_whitespace().position(|n| n == name).unwrap();
            values.split_whitespace().nth(k).unwrap().parse().unwrap()
        };
        Traffic {
            rx_bytes: eth0[0],
            rx_packets: eth0[1],
            tx_bytes: eth0[8],
            tx_packets: eth0[9],
            in_mcast: field("InMcastPkts"),
            out_mcast: field("OutMcastPkts"),
        }
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        // Deleting a namespace deletes its end of each veth, and with it the other end.
        for i in 1..=self.n {
            let _ = ip(&["netns", "del", &self.ns(i)]);
        }
        let _ = ip(&["netns", "del", &self.bridge()]);
    }
}

/// The hosts, or `None` after saying SKIPPED when namespaces cannot be made here (unless
/// `CPG_RBF_REQUIRE_NETNS=1`: then that fails the test).
fn hosts_or_skip(tag: &str) -> Option<Hosts> {
    match Hosts::make(tag, 3) {
        Ok(h) => Some(h),
        Err(e) if std::env::var("CPG_RBF_REQUIRE_NETNS").as_deref() != Ok("1") => {
            eprintln!(
                "SKIPPED (not a pass): cannot make network namespaces here ({e}); run as root"
            );
            None
        }
        Err(e) => panic!(
            "cannot make network namespaces ({e}) although CPG_RBF_REQUIRE_NETNS=1 says they work here"
        ),
    }
}

/// The paper's 5-s episodes (~0.1 s of wall each): an iteration's 11 take ~0.7 s on two
/// workers, so a worker killed just after a commit dies in the next iteration.
fn experiment(iterations: u32) -> String {
    pool::experiment(iterations, 5.0)
}

/// What every test here starts with: three hosts (`tag`; `None` where they cannot be made,
/// see [`hosts_or_skip`]), the pool folder of a run of `iterations`, and a worker in h2 and
/// one in h3 that know the trainer's host by `peer` ("": none).
struct Rig {
    hosts: Hosts,
    f: PoolFolder,
    domain: u16,
    workers: [NodeProcess; 2],
}

fn rig(tag: &str, iterations: u32, peer: &str) -> Option<Rig> {
    let hosts = hosts_or_skip(tag)?;
    let f = PoolFolder::new("pool_test", &experiment(iterations));
    let domain = ros_glue::private_domain_id(190);
    let workers = [2, 3].map(|i| worker_with_peers(&hosts, i, domain, peer, &f.logs));
    Some(Rig {
        hosts,
        f,
        domain,
        workers,
    })
}

/// A worker in host `i`, knowing the trainer's host by `CPG_RBF_DDS_PEERS` = `peer`.
fn worker_with_peers(hosts: &Hosts, i: usize, domain: u16, peer: &str, logs: &Path) -> NodeProcess {
    let addr = Hosts::addr(i);
    pool::worker_in(
        Some(&hosts.ns(i)),
        domain,
        &format!("worker_h{i}"),
        &[
            ("CPG_RBF_DDS_INTERFACES", &addr),
            ("CPG_RBF_DDS_PEERS", peer),
        ],
        logs,
    )
}

/// The trainer in h1, knowing the workers' hosts by `-p dds_peers:=[...]`.
fn trainer(hosts: &Hosts, domain: u16, exp: &Path, runs: &Path, logs: &Path) -> NodeProcess {
    let peers = format!("dds_peers:=[{},{}]", Hosts::addr(2), Hosts::addr(3));
    trainer_with_peers(hosts, domain, exp, runs, &peers, logs)
}

fn trainer_with_peers(
    hosts: &Hosts,
    domain: u16,
    exp: &Path,
    runs: &Path,
    peers: &str,
    logs: &Path,
) -> NodeProcess {
    let interfaces = format!("dds_interfaces:=[{}]", Hosts::addr(1));
    pool::trainer_in(
        Some(&hosts.ns(1)),
        domain,
        exp,
        runs,
        &["-p", peers, "-p", &interfaces],
        logs,
    )
}

/// Episodes per worker from the trainer's closing log lines
/// (`episode worker /worker_h2: 40 episode(s), ...`).
fn episodes_of(log: &str, worker: &str) -> u64 {
    let key = format!("episode worker {worker}: ");
    log.lines()
        .find_map(|l| l.split_once(&key))
        .and_then(|(_, rest)| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0)
}

#[test]
fn a_trainer_and_two_workers_on_three_hosts_with_unicast_peers_train_as_in_process() {
    let t0 = Instant::now();
    let Some(Rig {
        hosts,
        f,
        domain,
        workers: _workers,
    }) = rig("a", 4, &Hosts::addr(1))
    else {
        return;
    };
    let (logs, runs) = (&f.logs, &f.runs);
    let before: Vec<Traffic> = (1..=3).map(|i| hosts.traffic(i)).collect();
    let started = Instant::now();
    let mut tr = trainer(&hosts, domain, &f.exp, runs, logs);
    let mut joined = None;
    tr.wait_until("both workers joined", Duration::from_secs(30), || {
        let log = tr.log_text();
        if joined.is_none() && log.contains("episode worker /worker_h") {
            joined = Some(started.elapsed());
        }
        log.matches("joined (").count() >= 2
    });
    let both_joined = started.elapsed();
    let at_join: Vec<Traffic> = (1..=3).map(|i| hosts.traffic(i)).collect();
    let checkpoint = runs.join("pool_test/seed_9/checkpoint.json");
    tr.wait_until("the first iteration", Duration::from_secs(60), || {
        checkpoint.is_file()
    });
    let first_iteration = started.elapsed();
    let status = tr.wait_exit(Duration::from_secs(120));
    let run_time = started.elapsed();
    let log = tr.log_text();
    assert!(status.success(), "{log}");
    let after: Vec<Traffic> = (1..=3).map(|i| hosts.traffic(i)).collect();

    f.assert_equals_in_process("the run across hosts");
    let (e2, e3) = (
        episodes_of(&log, "/worker_h2"),
        episodes_of(&log, "/worker_h3"),
    );
    assert!(e2 > 0 && e3 > 0, "both workers worked ({e2}, {e3}):\n{log}");
    let d: Vec<Traffic> = after.iter().zip(&before).map(|(a, b)| *a - *b).collect();
    // From both joined to the end: requests, replies, their acknowledgements and the
    // workers' status (latched, 10 Hz), without the discovery before.
    let run: Vec<Traffic> = after.iter().zip(&at_join).map(|(a, b)| *a - *b).collect();
    let discovery: Vec<Traffic> = at_join.iter().zip(&before).map(|(a, b)| *a - *b).collect();
    for (i, t) in after.iter().enumerate() {
        assert_eq!(
            (t.out_mcast, t.in_mcast),
            (0, 0),
            "h{} sent or received multicast: {t:?}",
            i + 1
        );
    }
    let total = e2 + e3;
    let per = |t: &Traffic, n: u64| (t.rx_bytes + t.tx_bytes) as f64 / n as f64;
    println!(
        "across hosts: first worker joined {:.2} s after the trainer started, both {:.2} s, \
         first iteration committed {:.2} s, run {:.2} s; {total} episodes ({e2} on h2, {e3} \
         on h3); bytes on the veth (rx+tx) per episode from both joined to the end \
         (requests, replies, acks, 10 Hz worker status): h1 {:.0} B, h2 {:.0} B, h3 {:.0} B \
         ({} / {} packets rx / tx at h1); whole run incl. discovery: h1 {:.0} B; discovery \
         up to both joined: h1 {} B; multicast packets 0 on every host; test wall {:.1} s",
        joined.unwrap_or_default().as_secs_f64(),
        both_joined.as_secs_f64(),
        first_iteration.as_secs_f64(),
        run_time.as_secs_f64(),
        per(&run[0], total),
        per(&run[1], e2),
        per(&run[2], e3),
        run[0].rx_packets,
        run[0].tx_packets,
        per(&d[0], total),
        discovery[0].rx_bytes + discovery[0].tx_bytes,
        t0.elapsed().as_secs_f64(),
    );
    // A request is addressed to one worker: a worker host carries its own episodes'
    // requests and replies (and the status stream), never the other host's, so neither
    // carries the whole run's traffic that h1 does.
    assert!(
        d[1].rx_bytes + d[1].tx_bytes < d[0].rx_bytes + d[0].tx_bytes
            && d[2].rx_bytes + d[2].tx_bytes < d[0].rx_bytes + d[0].tx_bytes,
        "a worker host carried as much as the trainer's: {d:?}"
    );
}

#[test]
fn a_worker_sigkilled_on_one_host_leaves_the_run_to_the_other_with_the_same_result() {
    let t0 = Instant::now();
    let Some(Rig {
        hosts,
        f,
        domain,
        workers: [_w2, w3],
    }) = rig("k", 4, &Hosts::addr(1))
    else {
        return;
    };
    let (logs, runs) = (&f.logs, &f.runs);
    let mut tr = trainer(&hosts, domain, &f.exp, runs, logs);
    tr.wait_until("both workers joined", Duration::from_secs(30), || {
        tr.log_text().matches("joined (").count() >= 2
    });
    // Iteration 1 committed: the next one is under way on both workers.
    let checkpoint = runs.join("pool_test/seed_9/checkpoint.json");
    tr.wait_until("the first iteration", Duration::from_secs(60), || {
        checkpoint.is_file()
    });
    w3.signal("KILL");
    let killed = Instant::now();
    tr.wait_until(
        "the trainer noticed the kill",
        Duration::from_secs(30),
        || tr.log_text().contains("episode worker /worker_h3 lost"),
    );
    let noticed = killed.elapsed();
    let status = tr.wait_exit(Duration::from_secs(120));
    let log = tr.log_text();
    assert!(status.success(), "{log}");
    f.assert_equals_in_process("the run with a worker killed");
    let (e2, e3) = (
        episodes_of(&log, "/worker_h2"),
        episodes_of(&log, "/worker_h3"),
    );
    assert!(e3 > 0, "h3 worked before it died:\n{log}");
    assert!(e2 > e3, "h2 finished the run ({e2} vs {e3}):\n{log}");
    for i in 1..=3 {
        let t = hosts.traffic(i);
        assert_eq!((t.out_mcast, t.in_mcast), (0, 0), "h{i} multicast: {t:?}");
    }
    println!(
        "across hosts, h3's worker SIGKILLed after iteration 1: noticed {:.2} s after the kill; \
         {e2} episodes on h2, {e3} on h3; test wall {:.1} s",
        noticed.as_secs_f64(),
        t0.elapsed().as_secs_f64()
    );
    assert!(
        noticed < Duration::from_secs_f64(2.5),
        "the dead worker was noticed {noticed:?} after the kill"
    );
}

/// The control: the same hosts and nodes without peer lists multicast their discovery
/// (`OutMcastPkts` > 0), which the bridge does not pass, and find nobody.
#[test]
fn without_peer_lists_nothing_is_discovered_across_the_bridge() {
    let Some(Rig {
        hosts,
        f,
        domain,
        workers: _workers,
    }) = rig("c", 1, "")
    else {
        return;
    };
    let (logs, runs) = (&f.logs, &f.runs);
    let mut tr = trainer_with_peers(&hosts, domain, &f.exp, runs, "dds_peers:=[]", logs);
    tr.wait_until("the trainer waits", Duration::from_secs(30), || {
        tr.log_text().contains("waiting for episode workers")
    });
    // With multicast through, discovery takes well under a second (0.2 s with peers).
    std::thread::sleep(Duration::from_secs(4));
    tr.assert_running();
    let log = tr.log_text();
    assert!(
        !log.contains("joined ("),
        "discovered without peers:\n{log}"
    );
    for i in 1..=3 {
        let t = hosts.traffic(i);
        assert!(t.out_mcast > 0, "h{i} tried multicast: {t:?}");
    }
}
