//! The run: start the nodes, walk, break R2 in the simulation only, wait for
//! policy_manager to find it and the controller to run the MORF-D policy, walk, repair and
//! clear, wait for the swap back, walk, stop every node, report from the bag.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bag_recorder::Bag;
use cpg_rbf_msgs::{
    RosService,
    builtin_interfaces::Time,
    msg::{ControllerState, LegFaults, Policy},
    nav_msgs::Odometry,
    srv::{
        SetLegBroken, SetLegBrokenRequest, SetLegBrokenResponse, SetLegFault, SetLegFaultRequest,
        SetLegFaultResponse,
    },
};
use futures::StreamExt;
use ros_glue::{RosArgs, RosNode, qos, ros2_client::Client};

use crate::processes::Nodes;
use crate::report::{self, AnalysisOptions, MIN_WALK_SPEED_M_S, topics};

/// The broken leg (the fault map's `R2=morf_d_semi_indirect`, the paper's MORF-D).
pub const LEG: &str = "R2";

/// How the simulation is paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Real time (60 Hz on wall time), as a robot runs.
    Paced,
    /// As fast as the controller answers.
    Lockstep,
}

impl Mode {
    fn as_str(self) -> &'static str {
        match self {
            Mode::Paced => "paced",
            Mode::Lockstep => "lockstep",
        }
    }
}

/// What a run is told.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoOptions {
    /// Output folder: `bag/`, `logs/`, `report/` (must not exist or be empty).
    pub out: PathBuf,
    /// Sim seconds of each of the three walks.
    pub walk_s: f64,
    /// Pacing of the simulation.
    pub mode: Mode,
    /// Where the node executables are.
    pub bin_dir: PathBuf,
    /// The repository (its `config/`, `robots/`).
    pub repo: PathBuf,
    /// Sim seconds policy_manager has to find the broken leg.
    pub detect_timeout_s: f64,
    /// Policy on six legs (policy_manager's fault map entry `none`).
    pub healthy_policy: String,
    /// Policy with R2 broken (the entry `R2`).
    pub broken_policy: String,
}

/// What a run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Every check of the report held and every node stopped cleanly.
    pub passed: bool,
    /// The bag folder.
    pub bag: PathBuf,
    /// The report folder (if the report was made).
    pub report: Option<PathBuf>,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// Stopped early by the interrupt (no report).
    pub interrupted: bool,
}

fn secs(t: &Time) -> f64 {
    f64::from(t.sec) + f64::from(t.nanosec) * 1e-9
}

#[derive(Debug, Default)]
struct Live {
    /// Latest odometry: (sim s, walked along the heading m, z m), and when it changed.
    odom: Option<(f64, f64, f64)>,
    /// First (sim s, tilt deg) with the body tilted past `FLIPPED_TILT_DEG`.
    fell: Option<(f64, f64)>,
    /// Walked along the heading since the start, m; the previous (x, y, yaw).
    walked: f64,
    prev: Option<(f64, f64, f64)>,
    odom_at: Option<Instant>,
    faults: Vec<LegFaults>,
    policies: Vec<Policy>,
    /// (sim s of the first tick, policy) for every policy the controller switched to.
    switches: Vec<(f64, String)>,
    current: String,
}

type Shared = Arc<Mutex<Live>>;

fn lock(s: &Shared) -> std::sync::MutexGuard<'_, Live> {
    s.lock().unwrap_or_else(|p| p.into_inner())
}

/// Prints a phase line, prefixed with wall seconds since the start.
struct Say(Instant);

impl Say {
    fn line(&self, msg: impl std::fmt::Display) {
        use std::io::Write as _;
        println!("[{:6.1} s] {msg}", self.0.elapsed().as_secs_f64());
        let _ = std::io::stdout().flush();
    }
}

async fn call<S: RosService>(
    node: &RosNode,
    client: &Client<S::Request, S::Response>,
    request: S::Request,
) -> anyhow::Result<S::Response>
where
    S::Request: Clone,
{
    node.wait_for_service(client, Duration::from_secs(30))
        .await?;
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        match tokio::time::timeout(
            Duration::from_secs(2),
            client.async_call_service(request.clone()),
        )
        .await
        {
            Ok(Ok(r)) => return Ok(r),
            Ok(Err(e)) => anyhow::bail!("service {}: {e:?}", S::TYPE_NAME),
            Err(_) if Instant::now() > deadline => {
                anyhow::bail!("service {}: no reply within 30 s", S::TYPE_NAME)
            }
            Err(_) => {}
        }
    }
}

/// Polls `f` until it returns `Some`, checking every node is alive and that sim time
/// moves; `wall_limit` bounds the wait.
async fn until<T>(
    live: &Shared,
    nodes: &mut Nodes,
    what: &str,
    wall_limit: Duration,
    mut f: impl FnMut(&Live) -> Option<T>,
) -> anyhow::Result<T> {
    let t0 = Instant::now();
    loop {
        {
            let l = lock(live);
            if let Some(v) = f(&l) {
                return Ok(v);
            }
            if let Some((t, tilt)) = l.fell {
                anyhow::bail!(
                    "{what}: MORF fell over at {t:.2} s (body tilted {tilt:.0} deg from \
                     upright): the simulated gait flipped it; run the demo again"
                );
            }
            if let Some(at) = l.odom_at
                && at.elapsed() > Duration::from_secs(20)
            {
                anyhow::bail!("{what}: the simulation stopped (no odometry for 20 s)");
            }
        }
        nodes.check_running()?;
        anyhow::ensure!(
            t0.elapsed() < wall_limit,
            "{what}: not within {:.0} s",
            wall_limit.as_secs_f64()
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Walks `walk_s` of sim time from now; prints progress; returns (from (t, x), to (t, x)).
async fn walk(
    live: &Shared,
    nodes: &mut Nodes,
    say: &Say,
    what: &str,
    walk_s: f64,
    wall_limit: Duration,
) -> anyhow::Result<((f64, f64), (f64, f64))> {
    let (t0, x0, _) = until(live, nodes, "odometry", Duration::from_secs(30), |l| l.odom).await?;
    let mut next_print = t0 + 10.0;
    let end = until(live, nodes, what, wall_limit, |l| {
        let (t, x, _) = l.odom?;
        if t >= next_print && t < t0 + walk_s - 1.0 {
            say.line(format!("  {what}: {:.2} m at {t:.1} s", x - x0));
            next_print += 10.0;
        }
        (t >= t0 + walk_s).then_some((t, x))
    })
    .await?;
    Ok(((t0, x0), end))
}

fn speed(from: (f64, f64), to: (f64, f64)) -> f64 {
    let dt = to.0 - from.0;
    if dt > 0.0 { (to.1 - from.1) / dt } else { 0.0 }
}

fn spawn_subscriptions(node: &mut RosNode, live: &Shared) -> anyhow::Result<()> {
    follow::<Odometry>(node, "odom", qos::SENSOR, live, |g, o| {
        let t = secs(&o.header.stamp);
        let p = &o.pose.pose.position;
        let q = &o.pose.pose.orientation;
        let yaw = (2.0 * (q.w * q.z + q.x * q.y)).atan2(1.0 - 2.0 * (q.y * q.y + q.z * q.z));
        if let Some((x, y, h)) = g.prev {
            g.walked += (p.x - x) * h.cos() + (p.y - y) * h.sin();
        }
        g.prev = Some((p.x, p.y, yaw));
        g.odom = Some((t, g.walked, p.z));
        let tilt = report::tilt_deg(q.x, q.y);
        if tilt > report::FLIPPED_TILT_DEG && g.fell.is_none() {
            g.fell = Some((t, tilt));
        }
        g.odom_at = Some(Instant::now());
    })?;
    follow::<LegFaults>(node, "leg_faults", qos::LATCHED, live, |g, f| {
        g.faults.push(f)
    })?;
    follow::<Policy>(node, "active_policy", qos::LATCHED, live, |g, p| {
        g.policies.push(p)
    })?;
    follow::<ControllerState>(node, topics::CONTROLLER_STATE, qos::STATE, live, |g, st| {
        let known = g.policies.iter().any(|p| p.name == st.active_policy);
        if st.active_policy != g.current && known {
            g.current = st.active_policy.clone();
            g.switches
                .push((secs(&st.header.stamp), st.active_policy.clone()));
        }
    })
}

/// Subscribes to `topic` and hands every sample to `on_sample` with the live record locked,
/// for as long as `node` lives.
fn follow<M: cpg_rbf_msgs::RosMessage + Send + 'static>(
    node: &mut RosNode,
    topic: &str,
    qos: ros_glue::ros2_client::QosProfile,
    live: &Shared,
    on_sample: impl Fn(&mut Live, M) + Send + 'static,
) -> anyhow::Result<()> {
    let sub = node.subscription::<M>(topic, qos)?;
    let l = Arc::clone(live);
    node.attach_task(tokio::spawn(async move {
        let s = sub.async_stream();
        futures::pin_mut!(s);
        while let Some(item) = s.next().await {
            if let Ok((m, _)) = item {
                on_sample(&mut lock(&l), m);
            }
        }
    }));
    Ok(())
}

/// Breaks (or repairs) [`LEG`] in the simulation through sim_bridge's service.
async fn set_leg_broken(
    me: &RosNode,
    client: &Client<SetLegBrokenRequest, SetLegBrokenResponse>,
    broken: bool,
) -> anyhow::Result<()> {
    let leg = LEG.to_string();
    let r = call::<SetLegBroken>(me, client, SetLegBrokenRequest { leg, broken }).await?;
    anyhow::ensure!(r.success, "set_leg_broken {LEG} {broken}: {}", r.message);
    Ok(())
}

fn policy_line(l: &Live, name: &str) -> String {
    match l.policies.iter().rev().find(|p| p.name == name) {
        Some(p) => format!(
            "{name} ({} {}, training return {:.2} at iteration {})",
            p.controller, p.encoding, p.return_value, p.iteration
        ),
        None => name.to_string(),
    }
}

/// The experiment's steps; an `Err` is a failed step (the run still stops and reports).
async fn steps(
    opts: &DemoOptions,
    me: &RosNode,
    clients: &Clients,
    live: &Shared,
    nodes: &mut Nodes,
    say: &Say,
) -> anyhow::Result<()> {
    let (broken_client, fault_client) = (&clients.broken, &clients.fault);
    // A walk may take longer than its sim time when the machine is slow (paced) and much
    // less in lockstep.
    let wall_limit = Duration::from_secs_f64(opts.walk_s * 4.0 + 60.0);

    let first = until(
        live,
        nodes,
        "the first policy",
        Duration::from_secs(90),
        |l| l.switches.first().map(|s| s.1.clone()),
    )
    .await?;
    say.line(format!(
        "policy_manager: {} active; MORF walks on six legs",
        policy_line(&lock(live), &first)
    ));
    let (a, b) = walk(live, nodes, say, "six legs", opts.walk_s, wall_limit).await?;
    say.line(format!(
        "six legs: {:.2} m in {:.1} s of sim time ({:.3} m/s)",
        b.1 - a.1,
        b.0 - a.0,
        speed(a, b)
    ));
    let false_faults: Vec<String> = lock(live)
        .faults
        .iter()
        .filter(|f| !f.broken_legs.is_empty())
        .map(|f| format!("{:?} ({})", f.broken_legs, f.source))
        .collect();
    anyhow::ensure!(
        false_faults.is_empty(),
        "a healthy leg was found faulty: {false_faults:?}"
    );

    // Counted before the break: the swap can follow the detection within a tick.
    let n_switches = lock(live).switches.len();
    set_leg_broken(me, broken_client, true).await?;
    let break_t = lock(live).odom.map_or(0.0, |o| o.0);
    let n_faults = lock(live).faults.len();
    say.line(format!(
        "{LEG} broken in the simulation at {break_t:.2} s (sim_bridge ~/set_leg_broken; \
         policy_manager is not told)"
    ));
    let found = until(
        live,
        nodes,
        "policy_manager finding the broken leg",
        wall_limit,
        |l| {
            if let Some(f) = l.faults[n_faults..]
                .iter()
                .find(|f| !f.broken_legs.is_empty())
            {
                return Some(Ok(f.clone()));
            }
            let t = l.odom.map_or(0.0, |o| o.0);
            (t > break_t + opts.detect_timeout_s).then_some(Err(t))
        },
    )
    .await?
    .map_err(|t| {
        anyhow::anyhow!(
            "{LEG} not found faulty within {:.0} s of sim time (at {t:.1} s)",
            opts.detect_timeout_s
        )
    })?;
    let found_t = secs(&found.header.stamp);
    say.line(format!(
        "policy_manager: {} faulty by {} at {found_t:.2} s, {:.2} s after the break",
        found.broken_legs.join(","),
        found.source,
        found_t - break_t
    ));
    let (swap_t, swap_to) = until(live, nodes, "the swap", Duration::from_secs(30), |l| {
        l.switches.get(n_switches).cloned()
    })
    .await?;
    say.line(format!(
        "cpg_rbf_controller: first tick on {} at {swap_t:.2} s, {:.3} s after detection",
        policy_line(&lock(live), &swap_to),
        swap_t - found_t
    ));
    let (a, b) = walk(live, nodes, say, "five legs", opts.walk_s, wall_limit).await?;
    let v = speed(a, b);
    say.line(format!(
        "{LEG} broken, {swap_to}: {:.2} m in {:.1} s ({v:.3} m/s)",
        b.1 - a.1,
        b.0 - a.0
    ));
    anyhow::ensure!(
        v >= MIN_WALK_SPEED_M_S,
        "MORF did not keep walking after the swap ({v:.3} m/s)"
    );

    set_leg_broken(me, broken_client, false).await?;
    let n_switches = lock(live).switches.len();
    let r = call::<SetLegFault>(
        me,
        fault_client,
        SetLegFaultRequest {
            legs: vec![LEG.into()],
            broken: false,
        },
    )
    .await?;
    anyhow::ensure!(r.success, "set_leg_fault {LEG} false: {}", r.message);
    let t = lock(live).odom.map_or(0.0, |o| o.0);
    say.line(format!(
        "{LEG} repaired in the simulation and the fault cleared at {t:.2} s \
         (policy_manager ~/set_leg_fault broken: false -> {})",
        r.active_policy
    ));
    let (back_t, back) = until(live, nodes, "the swap back", Duration::from_secs(30), |l| {
        l.switches.get(n_switches).cloned()
    })
    .await?;
    say.line(format!(
        "cpg_rbf_controller: first tick back on {back} at {back_t:.2} s"
    ));
    let (a, b) = walk(live, nodes, say, "six legs again", opts.walk_s, wall_limit).await?;
    say.line(format!(
        "repaired, {back}: {:.2} m in {:.1} s ({:.3} m/s)",
        b.1 - a.1,
        b.0 - a.0,
        speed(a, b)
    ));
    Ok(())
}

/// Runs the demo. `interrupt` completing (Ctrl-C) stops it early: the nodes are stopped,
/// the bag closed, no report is made.
pub async fn run(
    opts: &DemoOptions,
    interrupt: impl std::future::Future<Output = ()>,
) -> anyhow::Result<Outcome> {
    let started = Instant::now();
    let say = Say(started);
    prepare_out(&opts.out)?;
    let bag = opts.out.join("bag");
    let logs = opts.out.join("logs");
    std::fs::create_dir_all(&logs)?;
    let mut nodes = Nodes::new(&opts.bin_dir, &opts.repo, &logs);
    for n in [
        "bag_recorder",
        "sim_bridge",
        "cpg_rbf_controller",
        "policy_manager",
    ] {
        nodes.exe(n)?;
    }
    let mut record_topics = bag_recorder::default_topics();
    record_topics.push(topics::CONTROLLER_STATE.into());
    say.line(format!(
        "output {}; node logs in {}",
        opts.out.display(),
        logs.display()
    ));
    // The recorder first, so that it sees the other nodes' first messages.
    nodes.start(
        "bag_recorder",
        &[
            "-p".into(),
            format!("output:={}", bag.display()),
            "-p".into(),
            format!("topics:=[{}]", record_topics.join(", ")),
        ],
    )?;
    nodes.start(
        "sim_bridge",
        &[
            "-p".into(),
            "robot:=morf".into(),
            "-p".into(),
            format!("mode:={}", opts.mode.as_str()),
        ],
    )?;
    nodes.start(
        "cpg_rbf_controller",
        &[
            "-p".into(),
            "robot:=morf".into(),
            "-p".into(),
            "use_sim_time:=true".into(),
        ],
    )?;
    nodes.start(
        "policy_manager",
        &[
            "-p".into(),
            "robot:=morf".into(),
            "-p".into(),
            "use_sim_time:=true".into(),
            "-p".into(),
            format!(
                "fault_policies:=[\"none={}\", \"{LEG}={}\"]",
                opts.healthy_policy, opts.broken_policy
            ),
        ],
    )?;
    say.line(format!(
        "started {} (sim_bridge {}, MORF; controller and policy_manager on sim time)",
        nodes.names().join(", "),
        opts.mode.as_str()
    ));

    let mut me = RosNode::builder("cpg_rbf_demo")
        .args(RosArgs::parse(
            ["cpg_rbf_demo", "--ros-args", "--disable-rosout-logs"].map(String::from),
        )?)
        .build()?;
    let live: Shared = Arc::default();
    spawn_subscriptions(&mut me, &live)?;
    let broken_client = me.client::<SetLegBroken>("/sim_bridge/set_leg_broken")?;
    let fault_client = me.client::<SetLegFault>("/policy_manager/set_leg_fault")?;
    let clients = Clients {
        broken: broken_client,
        fault: fault_client,
    };

    let result = tokio::select! {
        r = steps(opts, &me, &clients, &live, &mut nodes, &say) => Some(r),
        _ = interrupt => None,
    };
    let interrupted = result.is_none();
    let step_error = match result {
        Some(Err(e)) => {
            say.line(format!("FAILED: {e:#}"));
            true
        }
        Some(Ok(())) => false,
        None => {
            say.line("interrupted: stopping the nodes");
            false
        }
    };
    drop(me);
    say.line("stopping the nodes (SIGTERM; the recorder last, so that it closes the bag)");
    let ended = tokio::task::spawn_blocking(move || {
        nodes.stop(
            &[
                "cpg_rbf_controller",
                "policy_manager",
                "sim_bridge",
                "bag_recorder",
            ],
            Duration::from_secs(20),
        )
    })
    .await?;
    let mut clean = true;
    for s in &ended {
        say.line(format!("  {s}"));
        clean &= s.ended.is_clean();
    }
    if !clean {
        say.line(format!(
            "a node did not stop cleanly; its log is in {}",
            logs.display()
        ));
    }
    if interrupted {
        return Ok(Outcome {
            passed: false,
            bag,
            report: None,
            wall_s: started.elapsed().as_secs_f64(),
            interrupted: true,
        });
    }

    let report_dir = opts.out.join("report");
    let made = make_report(&bag, &report_dir, &say);
    let passed = match &made {
        Ok(p) => *p && clean && !step_error,
        Err(e) => {
            say.line(format!("no report: {e:#}"));
            false
        }
    };
    let wall_s = started.elapsed().as_secs_f64();
    say.line(format!(
        "{} in {wall_s:.0} s; bag {}, report {}",
        if passed { "PASS" } else { "FAIL" },
        bag.display(),
        report_dir.join("report.md").display()
    ));
    Ok(Outcome {
        passed,
        bag,
        report: made.is_ok().then_some(report_dir),
        wall_s,
        interrupted: false,
    })
}

struct Clients {
    broken: Client<SetLegBrokenRequest, SetLegBrokenResponse>,
    fault: Client<SetLegFaultRequest, SetLegFaultResponse>,
}

/// Reads the bag, writes the report into `dir`, prints the checks; Ok(passed).
fn make_report(bag: &Path, dir: &Path, say: &Say) -> anyhow::Result<bool> {
    let b = Bag::open(bag)?;
    let a = report::analyze(&b, &AnalysisOptions::default())?;
    let files = report::write_report(&a, dir)?;
    say.line(format!(
        "report from the bag ({} messages): walked {:.2} m along the heading ({:.2} m along x)",
        b.messages().len(),
        a.walked_m(),
        a.distance_m
    ));
    for c in &a.checks {
        say.line(format!(
            "  [{}] {}: {}",
            if c.ok { "ok" } else { "FAILED" },
            c.what,
            c.detail
        ));
    }
    say.line(format!(
        "  {} and {} figures in {}",
        files
            .markdown
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().to_string()),
        files.figures.len(),
        dir.display()
    ));
    Ok(a.passed())
}

fn prepare_out(out: &Path) -> anyhow::Result<()> {
    if out.exists() && std::fs::read_dir(out)?.next().is_some() {
        anyhow::bail!(
            "output folder {} exists and is not empty: choose another --out",
            out.display()
        );
    }
    std::fs::create_dir_all(out)?;
    Ok(())
}
