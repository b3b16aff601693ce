//! The workspace reads as layers (nodes/README.md): a crate depends only on crates of its
//! own layer folder or of a layer below it, in normal and in dev-dependencies alike. Read
//! from `cargo metadata`, so a new dependency that climbs a layer fails here.

use std::collections::BTreeMap;
use std::process::Command;

/// The layers from the bottom up: a folder under nodes/, or `msgs` (the interface
/// package). A crate may use its own layer and every layer before it in this list;
/// `tests/system` sits on top of all.
const LAYERS: [&str; 9] = [
    "nodes/core",
    "nodes/test_peers",
    "nodes/simulation",
    "nodes/training",
    "nodes/hardware",
    "msgs",
    "nodes/ros",
    "nodes/ros_nodes",
    "nodes/tools",
];

/// Layers that sit at the same height and must not use each other.
const SIDE_BY_SIDE: [(&str, &str); 2] = [
    ("nodes/training", "nodes/hardware"),
    ("msgs", "nodes/hardware"),
];

fn rank(layer: &str) -> usize {
    if layer == "tests/system" {
        return LAYERS.len();
    }
    LAYERS
        .iter()
        .position(|l| *l == layer)
        .unwrap_or_else(|| panic!("{layer} is not a layer of nodes/README.md"))
}

#[test]
fn no_crate_depends_on_a_layer_above_its_own() {
    let root = cpg_rbf::workspace_root();
    let out = Command::new(env!("CARGO"))
        .args([
            "metadata",
            "--no-deps",
            "--offline",
            "--format-version",
            "1",
        ])
        .current_dir(&root)
        .output()
        .expect("cargo metadata");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).expect("metadata JSON");
    let root = root.canonicalize().expect("workspace root");
    // package name -> its layer (the folder above the crate's own).
    let mut layer_of = BTreeMap::new();
    for p in meta["packages"].as_array().expect("packages") {
        let manifest = std::path::Path::new(p["manifest_path"].as_str().expect("manifest"));
        let dir = manifest.parent().expect("crate folder");
        let rel = dir
            .strip_prefix(&root)
            .expect("a member inside the workspace");
        let layer =
            if rel == std::path::Path::new("msgs") || rel == std::path::Path::new("tests/system") {
                rel.to_string_lossy().into_owned()
            } else {
                rel.parent()
                    .expect("a crate inside a layer folder")
                    .to_string_lossy()
                    .into_owned()
            };
        rank(&layer);
        layer_of.insert(p["name"].as_str().expect("name").to_string(), layer);
    }
    assert!(layer_of.len() >= 20, "{layer_of:?}");
    let mut climbs = Vec::new();
    for p in meta["packages"].as_array().expect("packages") {
        let name = p["name"].as_str().expect("name");
        let own = &layer_of[name];
        for d in p["dependencies"].as_array().expect("dependencies") {
            let dep = d["name"].as_str().expect("dependency name");
            let Some(theirs) = layer_of.get(dep) else {
                continue; // not a workspace crate
            };
            let side = SIDE_BY_SIDE
                .iter()
                .any(|(a, b)| (own == a && theirs == b) || (own == b && theirs == a));
            if rank(theirs) > rank(own) || side {
                climbs.push(format!("{name} ({own}) -> {dep} ({theirs})"));
            }
        }
    }
    assert!(
        climbs.is_empty(),
        "dependencies that climb a layer: {climbs:#?}"
    );
}
