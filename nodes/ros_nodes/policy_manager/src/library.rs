//! The policy library: every `*.yaml` / `*.yml` policy file of one folder, by file stem.
//!
//! Training writes policies while the node runs, so the folder is scanned again (on
//! requests and periodically): new files are added, changed ones reloaded, deleted ones
//! dropped. A file that fails to load is reported once (per version of the file) with the
//! error naming the file and the field, and skipped; it never stops the node. Hidden files
//! (`.name.yaml.tmp-*` of an atomic save) are ignored.

use std::{
    collections::BTreeMap,
    path::{Path, PathBuf},
    time::SystemTime,
};

use cpg_rbf::Policy;

/// Larger files are not read (reported as failed): the largest policy the suite makes (a
/// direct encoding of a hexapod, 360 weights) is about 20 kB, and a stray 50 MB file would
/// otherwise hold the scan (on the request path) up for seconds. The limit of every policy
/// reader (`Policy::load`, which also never reads more than this from a growing file).
pub const MAX_POLICY_FILE_BYTES: u64 = cpg_rbf::policy::limits::MAX_FILE_BYTES;

/// Most policy files read from one folder (the rest are reported and skipped).
pub const MAX_POLICY_FILES: usize = 1000;

/// One loaded policy.
#[derive(Debug, Clone, PartialEq)]
pub struct LibraryEntry {
    /// Its name: the file stem.
    pub name: String,
    /// The file.
    pub path: PathBuf,
    /// The validated policy.
    pub policy: Policy,
    stamp: FileStamp,
}

/// A file that could not be loaded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LoadFailure {
    /// The file.
    pub path: PathBuf,
    /// Why (names the file and the field).
    pub error: String,
}

/// What a [`PolicyLibrary::scan`] changed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ScanReport {
    /// Policies new in the library.
    pub added: Vec<String>,
    /// Policies whose file changed and was reloaded.
    pub updated: Vec<String>,
    /// Policies whose file is gone (or now fails to load).
    pub removed: Vec<String>,
    /// Files that failed to load, reported for the first time (or changed and still bad).
    pub failed: Vec<LoadFailure>,
    /// The folder could not be read (reported once until it can be again).
    pub dir_error: Option<String>,
}

impl ScanReport {
    /// True if the library changed.
    pub fn changed(&self) -> bool {
        !(self.added.is_empty() && self.updated.is_empty() && self.removed.is_empty())
    }

    /// True if `name` was added or reloaded.
    pub fn touched(&self, name: &str) -> bool {
        self.added.iter().chain(&self.updated).any(|n| n == name)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct FileStamp {
    modified: Option<SystemTime>,
    len: u64,
}

impl FileStamp {
    fn of(path: &Path) -> Option<FileStamp> {
        let meta = std::fs::metadata(path).ok()?;
        meta.is_file().then(|| FileStamp {
            modified: meta.modified().ok(),
            len: meta.len(),
        })
    }
}

/// The policies of one folder; see the module docs.
#[derive(Debug, Clone)]
pub struct PolicyLibrary {
    dir: PathBuf,
    entries: BTreeMap<String, LibraryEntry>,
    failures: BTreeMap<PathBuf, (FileStamp, String)>,
    dir_error: Option<String>,
}

/// True for a file name the library reads: `*.yaml` or `*.yml`, not hidden.
pub fn is_policy_file(path: &Path) -> bool {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy())
        .unwrap_or_default();
    !name.starts_with('.')
        && path.extension().is_some_and(|e| e == "yaml" || e == "yml")
        && path.file_stem().is_some_and(|s| !s.is_empty())
}

impl PolicyLibrary {
    /// An empty library of folder `dir` (call [`PolicyLibrary::scan`] to load it).
    pub fn new(dir: impl Into<PathBuf>) -> PolicyLibrary {
        PolicyLibrary {
            dir: dir.into(),
            entries: BTreeMap::new(),
            failures: BTreeMap::new(),
            dir_error: None,
        }
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Reads the folder again; see the module docs.
    pub fn scan(&mut self) -> ScanReport {
        let mut report = ScanReport::default();
        let mut paths: Vec<PathBuf> = match std::fs::read_dir(&self.dir) {
            Ok(rd) => {
                self.dir_error = None;
                rd.filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| is_policy_file(p))
                    .collect()
            }
            Err(e) => {
                let text = format!("policy folder {}: {e}", self.dir.display());
                if self.dir_error.as_ref() != Some(&text) {
                    report.dir_error = Some(text.clone());
                }
                self.dir_error = Some(text);
                Vec::new()
            }
        };
        paths.sort();
        if paths.len() > MAX_POLICY_FILES {
            let text = format!(
                "policy folder {}: {} policy files, only the first {MAX_POLICY_FILES} (by name) are read",
                self.dir.display(),
                paths.len()
            );
            if self.dir_error.as_ref() != Some(&text) {
                report.dir_error = Some(text.clone());
            }
            self.dir_error = Some(text);
            paths.truncate(MAX_POLICY_FILES);
        }
        let mut seen: BTreeMap<String, PathBuf> = BTreeMap::new();
        for path in paths {
            let Some(stamp) = FileStamp::of(&path) else {
                continue;
            };
            let name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            if let Some(first) = seen.get(&name) {
                let error = format!(
                    "{}: policy name `{name}` is already taken by {}",
                    path.display(),
                    first.display()
                );
                self.fail(&mut report, path, stamp, error);
                continue;
            }
            seen.insert(name.clone(), path.clone());
            if let Some(e) = self.entries.get(&name)
                && e.path == path
                && e.stamp == stamp
            {
                continue;
            }
            if let Some((s, _)) = self.failures.get(&path)
                && *s == stamp
            {
                // Same bad file as before: reported already; not in the library.
                if self.entries.remove(&name).is_some() {
                    report.removed.push(name.clone());
                }
                seen.remove(&name);
                continue;
            }
            // A file over MAX_POLICY_FILE_BYTES is refused by its size, unread.
            let loaded = Policy::load(&path).map_err(|e| e.to_string());
            match loaded {
                Ok(policy) => {
                    self.failures.remove(&path);
                    let entry = LibraryEntry {
                        name: name.clone(),
                        path: path.clone(),
                        policy,
                        stamp,
                    };
                    match self.entries.insert(name.clone(), entry) {
                        Some(_) => report.updated.push(name),
                        None => report.added.push(name),
                    }
                }
                Err(e) => {
                    if self.entries.remove(&name).is_some() {
                        report.removed.push(name.clone());
                    }
                    seen.remove(&name);
                    self.fail(&mut report, path, stamp, e);
                }
            }
        }
        let gone: Vec<String> = self
            .entries
            .keys()
            .filter(|n| !seen.contains_key(*n))
            .cloned()
            .collect();
        for name in gone {
            self.entries.remove(&name);
            report.removed.push(name);
        }
        let names: Vec<&PathBuf> = seen.values().collect();
        self.failures
            .retain(|p, _| p.exists() && !names.contains(&p));
        report
    }

    fn fail(&mut self, report: &mut ScanReport, path: PathBuf, stamp: FileStamp, error: String) {
        let again = self.failures.get(&path).is_some_and(|(s, _)| *s == stamp);
        if !again {
            report.failed.push(LoadFailure {
                path: path.clone(),
                error: error.clone(),
            });
        }
        self.failures.insert(path, (stamp, error));
    }

    /// A policy by name.
    pub fn get(&self, name: &str) -> Option<&LibraryEntry> {
        self.entries.get(name)
    }

    /// Every loaded policy, by name.
    pub fn entries(&self) -> impl Iterator<Item = &LibraryEntry> {
        self.entries.values()
    }

    /// Names of the loaded policies, sorted.
    pub fn names(&self) -> Vec<String> {
        self.entries.keys().cloned().collect()
    }

    /// Number of loaded policies.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True if no policy is loaded.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Files that currently fail to load, with the reason.
    pub fn failures(&self) -> Vec<LoadFailure> {
        self.failures
            .iter()
            .map(|(path, (_, error))| LoadFailure {
                path: path.clone(),
                error: error.clone(),
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cpg_rbf::{ControllerKind, Encoding, NetworkSettings};

    fn morf() -> cpg_rbf::RobotSpec {
        robot_model::RobotModel::load_by_name("morf").unwrap().spec
    }

    fn policy(encoding: Encoding) -> Policy {
        Policy::initial(
            &morf(),
            ControllerKind::CpgRbf,
            encoding,
            NetworkSettings::default(),
        )
    }

    #[test]
    fn loads_every_policy_file_by_stem_and_skips_bad_ones_naming_file_and_field() {
        let dir = tempfile::tempdir().unwrap();
        policy(Encoding::Indirect)
            .save(dir.path().join("a.yaml"))
            .unwrap();
        policy(Encoding::SemiIndirect)
            .save(dir.path().join("b.yml"))
            .unwrap();
        std::fs::write(dir.path().join("notes.txt"), "not a policy").unwrap();
        std::fs::write(dir.path().join(".c.yaml.tmp-1"), "half").unwrap();
        let text = policy(Encoding::Indirect)
            .to_yaml()
            .replace("rbf_variance: 0.04", "rbf_variance: -1.0");
        std::fs::write(dir.path().join("bad_variance.yaml"), text).unwrap();
        std::fs::write(dir.path().join("garbage.yaml"), "weights: [1, 2").unwrap();
        let mut lib = PolicyLibrary::new(dir.path());
        let r = lib.scan();
        assert_eq!(r.added, ["a", "b"]);
        assert_eq!(lib.names(), ["a", "b"]);
        assert_eq!(r.failed.len(), 2, "{:?}", r.failed);
        let bad = r
            .failed
            .iter()
            .find(|f| f.path.ends_with("bad_variance.yaml"))
            .unwrap();
        assert!(bad.error.contains("bad_variance.yaml"), "{}", bad.error);
        assert!(bad.error.contains("network.rbf_variance"), "{}", bad.error);
        assert_eq!(
            lib.get("b").unwrap().policy.encoding,
            Encoding::SemiIndirect
        );

        // Nothing changed: nothing reported again.
        assert_eq!(lib.scan(), ScanReport::default());
        assert_eq!(lib.failures().len(), 2);
    }

    #[test]
    fn files_appearing_changing_and_vanishing_are_followed() {
        let dir = tempfile::tempdir().unwrap();
        let mut lib = PolicyLibrary::new(dir.path());
        assert!(lib.scan().added.is_empty());
        let path = dir.path().join("morf_indirect.yaml");
        policy(Encoding::Indirect).save(&path).unwrap();
        assert_eq!(lib.scan().added, ["morf_indirect"]);
        let mut p = policy(Encoding::Indirect);
        let mut w = p.params().to_vec();
        w[0] = 0.25;
        p.set_params(&w).unwrap();
        p.save(&path).unwrap();
        let r = lib.scan();
        assert_eq!(r.updated, ["morf_indirect"], "{r:?}");
        assert_eq!(lib.get("morf_indirect").unwrap().policy.params()[0], 0.25);
        // Broken by an editor: dropped and reported, then fixed again.
        std::fs::write(&path, "version: 1\n").unwrap();
        let r = lib.scan();
        assert_eq!(r.removed, ["morf_indirect"]);
        assert_eq!(r.failed.len(), 1);
        assert!(lib.get("morf_indirect").is_none());
        p.save(&path).unwrap();
        assert_eq!(lib.scan().added, ["morf_indirect"]);
        assert!(lib.failures().is_empty());
        std::fs::remove_file(&path).unwrap();
        assert_eq!(lib.scan().removed, ["morf_indirect"]);
    }

    #[test]
    fn a_missing_folder_is_reported_once_and_not_fatal() {
        let dir = tempfile::tempdir().unwrap();
        let mut lib = PolicyLibrary::new(dir.path().join("nope"));
        let r = lib.scan();
        assert!(
            r.dir_error.as_deref().is_some_and(|e| e.contains("nope")),
            "{r:?}"
        );
        assert_eq!(lib.scan(), ScanReport::default());
        std::fs::create_dir(dir.path().join("nope")).unwrap();
        policy(Encoding::Indirect)
            .save(dir.path().join("nope/x.yaml"))
            .unwrap();
        assert_eq!(lib.scan().added, ["x"]);
    }

    #[test]
    fn two_files_with_one_stem_keep_the_first() {
        let dir = tempfile::tempdir().unwrap();
        policy(Encoding::Indirect)
            .save(dir.path().join("p.yaml"))
            .unwrap();
        policy(Encoding::SemiIndirect)
            .save(dir.path().join("p.yml"))
            .unwrap();
        let mut lib = PolicyLibrary::new(dir.path());
        let r = lib.scan();
        assert_eq!(r.added, ["p"]);
        assert_eq!(lib.get("p").unwrap().policy.encoding, Encoding::Indirect);
        assert!(
            r.failed[0].error.contains("already taken"),
            "{:?}",
            r.failed
        );
    }

    /// A 50 MB file dropped in the library delayed a request by 4-5 s: it is not read.
    #[test]
    fn a_file_larger_than_a_policy_is_reported_not_read() {
        let dir = tempfile::tempdir().unwrap();
        let big = dir.path().join("huge.yaml");
        let f = std::fs::File::create(&big).unwrap();
        f.set_len(50 * 1024 * 1024).unwrap();
        policy(Encoding::Indirect)
            .save(dir.path().join("ok.yaml"))
            .unwrap();
        let mut lib = PolicyLibrary::new(dir.path());
        let t0 = std::time::Instant::now();
        let report = lib.scan();
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(1),
            "{:?}",
            t0.elapsed()
        );
        assert_eq!(lib.names(), ["ok"]);
        assert_eq!(report.failed.len(), 1, "{report:?}");
        assert!(
            report.failed[0].error.contains("huge.yaml")
                && report.failed[0].error.contains("bytes"),
            "{}",
            report.failed[0].error
        );
        assert!(lib.scan().failed.is_empty(), "reported once");
    }
}
