#![doc = include_str!("../README.md")]

use std::{
    io::{BufRead, BufReader, Read},
    path::PathBuf,
    process::{Child, Command, Stdio},
    sync::mpsc,
    time::{Duration, Instant},
};

use serde_json::Value;

/// The venv's python: `$CPG_RBF_VENV/bin/python` or `<repo>/.venv/bin/python`.
pub fn venv_python() -> PathBuf {
    let venv = std::env::var_os("CPG_RBF_VENV")
        .map(PathBuf::from)
        .unwrap_or_else(|| cpg_rbf::workspace_root().join(".venv"));
    let python = venv.join("bin/python");
    assert!(
        python.exists(),
        "the Cyclone DDS test peer needs the Python venv {}: run tests/python/setup.sh first",
        venv.display()
    );
    python
}

/// A running `cyclone_peer.py`; killed when dropped.
#[derive(Debug)]
pub struct Peer {
    child: Child,
    lines: mpsc::Receiver<String>,
    stderr: mpsc::Receiver<String>,
    what: String,
}

impl Peer {
    /// Starts `cyclone_peer.py --domain <domain> <args...>`.
    pub fn spawn(domain: u16, args: &[&str]) -> Peer {
        let python = venv_python();
        let script = cpg_rbf::workspace_root().join("tests/python/cyclone_peer.py");
        let interfaces = cpg_rbf::workspace_root().join("tests/python/interfaces");
        let mut child = Command::new(&python)
            .arg(&script)
            .arg("--domain")
            .arg(domain.to_string())
            .arg("--root")
            .arg(&interfaces)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", python.display()));
        let (tx, lines) = mpsc::channel();
        let stdout = child.stdout.take().expect("stdout");
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let (etx, stderr) = mpsc::channel();
        let mut err = child.stderr.take().expect("stderr");
        std::thread::spawn(move || {
            let mut text = String::new();
            let _ = err.read_to_string(&mut text);
            let _ = etx.send(text);
        });
        Peer {
            child,
            lines,
            stderr,
            what: format!("cyclone_peer {}", args.join(" ")),
        }
    }

    fn stderr_text(&mut self) -> String {
        let _ = self.child.kill();
        let _ = self.child.wait();
        self.stderr
            .recv_timeout(Duration::from_secs(2))
            .unwrap_or_default()
    }

    /// The next JSON line, or a panic naming the peer and its stderr.
    pub fn next_json(&mut self, timeout: Duration) -> Value {
        match self.lines.recv_timeout(timeout) {
            Ok(line) => serde_json::from_str(&line)
                .unwrap_or_else(|e| panic!("{}: bad JSON line {line:?}: {e}", self.what)),
            Err(_) => {
                let err = self.stderr_text();
                panic!(
                    "{}: nothing printed within {:.1} s; stderr:\n{err}",
                    self.what,
                    timeout.as_secs_f64()
                )
            }
        }
    }

    /// Like [`Peer::next_json`] but `None` on timeout (for polling while publishing).
    pub fn try_json(&mut self, timeout: Duration) -> Option<Value> {
        self.lines
            .recv_timeout(timeout)
            .ok()
            .and_then(|line| serde_json::from_str(&line).ok())
    }

    /// Waits for `{"ready": true}`.
    pub fn wait_ready(&mut self, timeout: Duration) {
        let v = self.next_json(timeout);
        assert_eq!(
            v["ready"],
            Value::Bool(true),
            "{}: expected ready, got {v}",
            self.what
        );
    }

    /// Waits for the process to exit 0.
    pub fn wait_success(&mut self, timeout: Duration) {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(status) = self.child.try_wait().expect("wait") {
                let err = self
                    .stderr
                    .recv_timeout(Duration::from_secs(2))
                    .unwrap_or_default();
                assert!(
                    status.success(),
                    "{} exited {status}; stderr:\n{err}",
                    self.what
                );
                return;
            }
            if Instant::now() > deadline {
                let err = self.stderr_text();
                panic!(
                    "{} still running after {timeout:?}; stderr:\n{err}",
                    self.what
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
