//! `cpg-rbf figures` turns runs into Figs. 6-8 and a results table, and `cpg-rbf episode`
//! plots a policy's gait: checked on a short real training run.

use std::process::Command;

fn cli() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cpg-rbf"))
}

/// Asserts that the command succeeded; shows its stderr otherwise.
fn succeeded(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn figures_and_table_from_two_short_runs() {
    let dir = tempfile::tempdir().unwrap();
    let exp = dir.path().join("fig_test.yaml");
    std::fs::write(
        &exp,
        "name: fig_test\nrobot: morf\ncontroller: cpg_rbf\nencoding: semi_indirect\niterations: 4\nrepeats: 2\nseed: 3\nhistory_every: 2\nepisode: { duration_s: 0.5, settle_s: 0.05 }\n",
    )
    .unwrap();
    let runs = dir.path().join("runs");
    let out = cli()
        .args(["train", "--quiet", "--runs"])
        .arg(&runs)
        .arg(&exp)
        .output()
        .unwrap();
    succeeded(&out);
    let figs = dir.path().join("figs");
    let out = cli()
        .args(["figures", "--runs"])
        .arg(&runs)
        .arg("--out")
        .arg(&figs)
        .output()
        .unwrap();
    succeeded(&out);
    for f in ["fig6_learning_curves", "fig7_sub_returns", "fig8_fig_test"] {
        for ext in ["png", "svg"] {
            let p = figs.join(format!("{f}.{ext}"));
            assert!(
                std::fs::metadata(&p)
                    .map(|m| m.len() > 1000)
                    .unwrap_or(false),
                "{} missing or empty",
                p.display()
            );
        }
    }
    let table = std::fs::read_to_string(figs.join("results.md")).unwrap();
    assert!(table.contains("### morf"), "{table}");
    let row = table
        .lines()
        .find(|l| l.starts_with("| s-indirect (fig_test)"))
        .expect("a row for the experiment");
    assert!(
        row.contains("| 2 (2) | 4 |"),
        "2 runs, both finished, 4 iterations: {row}"
    );

    let policy = runs.join("fig_test/seed_3/latest_policy.yaml");
    let plot = dir.path().join("ep");
    let out = cli()
        .arg("episode")
        .arg(&policy)
        .arg("--plot")
        .arg(&plot)
        .args(["--duration-s", "1"])
        .output()
        .unwrap();
    succeeded(&out);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(json["distance_m"].as_f64().unwrap().is_finite());
    assert_eq!(json["robot"], "morf");
    assert!(plot.join("episode.png").is_file() && plot.join("episode.svg").is_file());
}

#[test]
fn figures_without_runs_says_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let out = cli()
        .args(["figures", "--runs"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no runs found") && err.contains("cpg-rbf train"),
        "{err}"
    );
}
