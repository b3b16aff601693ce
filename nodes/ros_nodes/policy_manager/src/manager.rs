//! The policy manager without the middleware: the library, the active policy, the set of
//! broken legs and the fault map, and every request as a method returning an [`Outcome`]
//! (the service response plus what to publish). A refused request changes nothing.

use std::collections::{BTreeMap, HashMap};

use cpg_rbf::{Policy, RobotSpec};
use robot_model::RobotModel;

use crate::faults::{FaultMap, FaultSource, LegSet, format_legs, leg_names};
use crate::library::{PolicyLibrary, ScanReport};
use crate::state::SavedState;

/// Longest policy or leg name accepted in a request, bytes (a policy is named by its file
/// stem). Longer ones are refused without echoing them, so a bad request gets a small reply
/// (replies of any size reach a Cyclone DDS client since rustdds was patched: a fragmented
/// reply used to be rejected as malformed, patches/README.md).
pub const MAX_NAME_BYTES: usize = 255;

/// Most legs named in one request or sample.
pub const MAX_LEGS: usize = 64;

pub use ros_glue::names::shown;

/// The result of a request.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Outcome {
    /// The request was valid and done (see each method).
    pub success: bool,
    /// What happened, or why not.
    pub message: String,
    /// The active policy after the request ("" if none).
    pub active_policy: String,
    /// The active policy changed (or was reloaded): publish it on `active_policy`.
    pub policy_changed: bool,
    /// The set of broken legs changed: publish it on `leg_faults`.
    pub faults_changed: bool,
}

impl Outcome {
    fn refused(core: &ManagerCore, message: String) -> Outcome {
        Outcome {
            success: false,
            message,
            active_policy: core.active_name().to_string(),
            policy_changed: false,
            faults_changed: false,
        }
    }
}

/// A library policy in the `ListPolicies` response order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Listing {
    /// Policy names, sorted.
    pub names: Vec<String>,
    /// Robot of each.
    pub robots: Vec<String>,
    /// Encoding of each.
    pub encodings: Vec<String>,
    /// The active policy ("" if none).
    pub active_policy: String,
}

/// See the module docs.
#[derive(Debug)]
pub struct ManagerCore {
    base: RobotSpec,
    base_model: RobotModel,
    models: HashMap<String, Result<RobotModel, String>>,
    library: PolicyLibrary,
    fault_map: FaultMap,
    active: Option<(String, Policy)>,
    broken: BTreeMap<String, FaultSource>,
    last_source: FaultSource,
    pending: Option<String>,
}

impl ManagerCore {
    /// A manager of robot `base` (its legs and joints), with no active policy yet.
    pub fn new(base: RobotModel, library: PolicyLibrary, fault_map: FaultMap) -> ManagerCore {
        let mut models = HashMap::new();
        models.insert(base.spec.name.clone(), Ok(base.clone()));
        ManagerCore {
            base: base.spec.clone(),
            base_model: base,
            models,
            library,
            fault_map,
            active: None,
            broken: BTreeMap::new(),
            last_source: FaultSource::Service,
            pending: None,
        }
    }

    /// The robot.
    pub fn robot(&self) -> &RobotSpec {
        &self.base
    }

    /// The library.
    pub fn library(&self) -> &PolicyLibrary {
        &self.library
    }

    /// The fault map.
    pub fn fault_map(&self) -> &FaultMap {
        &self.fault_map
    }

    /// The active policy's name ("" if none).
    pub fn active_name(&self) -> &str {
        self.active.as_ref().map(|(n, _)| n.as_str()).unwrap_or("")
    }

    /// The active policy, as published.
    pub fn active(&self) -> Option<(&str, &Policy)> {
        self.active.as_ref().map(|(n, p)| (n.as_str(), p))
    }

    /// Broken legs, sorted.
    pub fn broken_legs(&self) -> LegSet {
        self.broken.keys().cloned().collect()
    }

    /// Which source broke each broken leg.
    pub fn broken_by(&self) -> &BTreeMap<String, FaultSource> {
        &self.broken
    }

    /// Who made the latest fault change.
    pub fn last_source(&self) -> FaultSource {
        self.last_source
    }

    /// A policy waiting to become active when it appears in the library (or is fixed).
    pub fn pending(&self) -> Option<&str> {
        self.pending.as_deref()
    }

    /// The library listing.
    pub fn list(&self) -> Listing {
        let entries: Vec<_> = self.library.entries().collect();
        Listing {
            names: entries.iter().map(|e| e.name.clone()).collect(),
            robots: entries.iter().map(|e| e.policy.robot.clone()).collect(),
            encodings: entries
                .iter()
                .map(|e| e.policy.encoding.as_str().to_string())
                .collect(),
            active_policy: self.active_name().to_string(),
        }
    }

    fn model(&mut self, robot: &str) -> Result<RobotModel, String> {
        self.models
            .entry(robot.to_string())
            .or_insert_with(|| RobotModel::load_by_name(robot).map_err(|e| e.to_string()))
            .clone()
    }

    /// Why library policy `name` cannot drive the robot, if it cannot: its `robot` must be
    /// the running robot or a configuration of it (`RobotModel::same_robot_as`, the rule
    /// cpg_rbf_controller applies too: MORF-D on MORF, not Alpha although its joints have
    /// MORF's names), and it must lay out on that robot.
    pub fn misfit(&mut self, name: &str, policy: &Policy) -> Option<String> {
        let model = match self.model(&policy.robot) {
            Ok(m) => m,
            Err(e) => return Some(format!("policy {name} is for robot {}: {e}", policy.robot)),
        };
        if !model.same_robot_as(&self.base_model) {
            return Some(format!(
                "policy {name} is for robot {} ({}), which is not robot {} ({}) nor a configuration of it",
                model.spec.name,
                model.urdf_path.display(),
                self.base.name,
                self.base_model.urdf_path.display(),
            ));
        }
        if let Err(e) = policy.layout_on(&model.spec) {
            return Some(format!(
                "policy {name} does not fit robot {}: {e}",
                model.spec.name
            ));
        }
        None
    }

    /// Makes library policy `name` active if it exists and fits; `Err(reason)` otherwise
    /// (nothing changes). `Ok(false)`: it was active already, unchanged.
    fn activate(&mut self, name: &str) -> Result<bool, String> {
        let Some(entry) = self.library.get(name) else {
            if let Some(f) = self
                .library
                .failures()
                .into_iter()
                .find(|f| f.path.file_stem().is_some_and(|s| s == name))
            {
                return Err(format!("policy `{name}` failed to load: {}", f.error));
            }
            let known = self.library.names();
            return Err(format!(
                "no policy `{name}` in {} (available: {})",
                self.library.dir().display(),
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            ));
        };
        let policy = entry.policy.clone();
        if let Some(reason) = self.misfit(name, &policy) {
            return Err(reason);
        }
        if self
            .active
            .as_ref()
            .is_some_and(|(n, p)| n == name && *p == policy)
        {
            return Ok(false);
        }
        self.active = Some((name.to_string(), policy));
        Ok(true)
    }

    /// What to save so that a restarted manager resumes where this one is.
    pub fn saved_state(&self) -> SavedState {
        SavedState {
            active_policy: self.active_name().to_string(),
            broken_legs: self
                .broken
                .iter()
                .map(|(l, s)| (l.clone(), s.as_str().to_string()))
                .collect(),
        }
    }

    /// Resumes a saved state (a restart while the suite runs): its broken legs (each with
    /// its source) and its active policy, which must be in the library and fit; otherwise
    /// the fault map's policy for those legs. Unknown legs refuse the whole state (nothing
    /// changes).
    pub fn restore(&mut self, saved: &SavedState) -> Outcome {
        let legs: Vec<String> = saved.broken_legs.keys().cloned().collect();
        if !legs.is_empty()
            && let Err(reason) = self.check_legs(&legs)
        {
            return Outcome::refused(self, format!("saved state not resumed: {reason}"));
        }
        let before = self.broken_legs();
        self.broken = saved
            .broken_legs
            .iter()
            .map(|(l, s)| (l.clone(), FaultSource::from_msg(s)))
            .collect();
        let faults_changed = before != self.broken_legs();
        let was = self.active_name().to_string();
        let (message, policy_ok) = match self.activate(&saved.active_policy) {
            Ok(_) => {
                self.pending = None;
                (
                    format!(
                        "resumed the saved state: {} active, broken legs {}",
                        saved.active_policy,
                        format_legs(&self.broken_legs())
                    ),
                    true,
                )
            }
            Err(reason) => (format!("saved policy not resumed: {reason}"), false),
        };
        if !policy_ok && let Some(name) = self.fault_map.policy_for(&self.broken_legs()) {
            let name = name.to_string();
            if self.activate(&name).is_err() {
                self.pending = Some(name);
            }
        }
        Outcome {
            success: policy_ok,
            message,
            active_policy: self.active_name().to_string(),
            policy_changed: self.active_name() != was,
            faults_changed,
        }
    }

    /// Reads the policy folder again; activates a pending policy that just appeared (or was
    /// fixed). Returns the scan report and, if the active policy changed, the outcome.
    pub fn rescan(&mut self) -> (ScanReport, Option<Outcome>) {
        let report = self.library.scan();
        let Some(name) = self.pending.clone() else {
            return (report, None);
        };
        if !report.touched(&name) {
            return (report, None);
        }
        let outcome = match self.activate(&name) {
            Ok(changed) => {
                self.pending = None;
                Outcome {
                    success: true,
                    message: format!("policy {name} appeared in the library and is now active"),
                    active_policy: name,
                    policy_changed: changed,
                    faults_changed: false,
                }
            }
            Err(reason) => {
                Outcome::refused(self, format!("pending policy still unusable: {reason}"))
            }
        };
        (report, Some(outcome))
    }

    /// Activates the initial policy: `name`, or if empty the fault map's policy for no
    /// broken legs. If it is not (yet) in the library it becomes pending.
    pub fn start(&mut self, name: &str) -> Outcome {
        let name = if name.is_empty() {
            match self.fault_map.policy_for(&LegSet::new()) {
                Some(n) => n.to_string(),
                None => {
                    return Outcome::refused(
                        self,
                        "no initial_policy and no fault_policies entry for `none`: no policy active until a swap".into(),
                    );
                }
            }
        } else {
            name.to_string()
        };
        match self.activate(&name) {
            Ok(changed) => Outcome {
                success: true,
                message: format!("initial policy {name} active"),
                active_policy: name,
                policy_changed: changed,
                faults_changed: false,
            },
            Err(reason) => {
                self.pending = Some(name.clone());
                Outcome::refused(
                    self,
                    format!(
                        "initial policy not active: {reason}; it becomes active when it appears"
                    ),
                )
            }
        }
    }

    /// `~/swap_policy`: activates library policy `name`. Refused (success false, nothing
    /// changes) for an empty or unknown name or a policy that does not fit the robot.
    pub fn swap(&mut self, name: &str) -> Outcome {
        let name = name.trim();
        if name.is_empty() {
            return Outcome::refused(self, "empty policy name".into());
        }
        if name.len() > MAX_NAME_BYTES {
            return Outcome::refused(
                self,
                format!(
                    "policy name {:?} is longer than {MAX_NAME_BYTES} bytes (a policy is named by its file stem); keeping {:?}",
                    shown(name),
                    self.active_name()
                ),
            );
        }
        match self.activate(name) {
            Ok(changed) => {
                self.pending = None;
                Outcome {
                    success: true,
                    message: if changed {
                        format!("swapped to {name}")
                    } else {
                        format!("{name} is already active")
                    },
                    active_policy: name.to_string(),
                    policy_changed: changed,
                    faults_changed: false,
                }
            }
            Err(reason) => {
                Outcome::refused(self, format!("{reason}; keeping {:?}", self.active_name()))
            }
        }
    }

    fn check_legs(&self, legs: &[String]) -> Result<LegSet, String> {
        if legs.is_empty() {
            return Err("no legs given".into());
        }
        if legs.len() > MAX_LEGS {
            return Err(format!(
                "{} legs given, more than {MAX_LEGS} (robot {} has {})",
                legs.len(),
                self.base.name,
                self.base.legs.len()
            ));
        }
        let mut set = LegSet::new();
        for leg in legs {
            let leg = leg.trim();
            if leg.is_empty() {
                return Err("empty leg name".into());
            }
            if leg.len() > MAX_NAME_BYTES {
                return Err(format!(
                    "leg name {:?} is longer than {MAX_NAME_BYTES} bytes",
                    shown(leg)
                ));
            }
            if self.base.leg_index(leg).is_none() {
                return Err(format!(
                    "robot {} has no leg `{leg}` (legs: {})",
                    self.base.name,
                    leg_names(&self.base).join(", ")
                ));
            }
            set.insert(leg.to_string());
        }
        Ok(set)
    }

    /// `~/set_leg_fault`: marks `legs` broken (or recovered), then runs the policy the
    /// fault map gives for the new set of broken legs. Refused (success false, nothing
    /// changes) for no legs, an empty or unknown leg name.
    pub fn set_leg_fault(&mut self, legs: &[String], broken: bool, source: FaultSource) -> Outcome {
        let set = match self.check_legs(legs) {
            Ok(s) => s,
            Err(reason) => return Outcome::refused(self, reason),
        };
        let mut next = self.broken.clone();
        for leg in &set {
            if broken {
                next.entry(leg.clone()).or_insert(source);
            } else {
                next.remove(leg);
            }
        }
        self.apply_faults(next, source)
    }

    /// A `leg_faults` sample from another node: the complete set of legs that `source`
    /// (the sample's `source` field) considers broken. Legs it names become broken
    /// (attributed to `source` unless already broken); legs attributed to `source` that it
    /// does not name recover; legs broken by other sources are left alone (a bridge
    /// reporting "no servo errors" does not undo a fault declared on the service). Unknown
    /// leg names refuse the whole sample.
    pub fn set_broken_legs(&mut self, legs: &[String], source: FaultSource) -> Outcome {
        let set = if legs.is_empty() {
            LegSet::new()
        } else {
            match self.check_legs(legs) {
                Ok(s) => s,
                Err(reason) => return Outcome::refused(self, reason),
            }
        };
        let mut next = self.broken.clone();
        next.retain(|l, s| *s != source || set.contains(l));
        for leg in set {
            next.entry(leg).or_insert(source);
        }
        self.apply_faults(next, source)
    }

    /// Servo faults cleared on `diagnostics`: recovers those of `legs` that a servo error
    /// broke (legs broken by other sources stay broken).
    pub fn clear_servo_faults(&mut self, legs: &[String]) -> Option<Outcome> {
        let mut next = self.broken.clone();
        next.retain(|l, s| !(legs.contains(l) && *s == FaultSource::ServoError));
        (next != self.broken).then(|| self.apply_faults(next, FaultSource::ServoError))
    }

    fn apply_faults(
        &mut self,
        next: BTreeMap<String, FaultSource>,
        source: FaultSource,
    ) -> Outcome {
        let before: LegSet = self.broken_legs();
        let after: LegSet = next.keys().cloned().collect();
        let faults_changed = before != after;
        if !faults_changed {
            return Outcome {
                success: true,
                message: format!("broken legs unchanged ({})", format_legs(&after)),
                active_policy: self.active_name().to_string(),
                policy_changed: false,
                faults_changed: false,
            };
        }
        self.broken = next;
        self.last_source = source;
        let legs_text = format_legs(&after);
        let (message, policy_changed) = match self.fault_map.policy_for(&after).map(str::to_string)
        {
            None => {
                self.pending = None;
                (
                    format!(
                        "broken legs now {legs_text}; no policy mapped to them in fault_policies, keeping {:?}",
                        self.active_name()
                    ),
                    false,
                )
            }
            Some(name) => match self.activate(&name) {
                Ok(true) => {
                    self.pending = None;
                    (
                        format!("broken legs now {legs_text}; swapped to {name}"),
                        true,
                    )
                }
                Ok(false) => {
                    self.pending = None;
                    (
                        format!("broken legs now {legs_text}; {name} is already active"),
                        false,
                    )
                }
                Err(reason) => {
                    self.pending = Some(name.clone());
                    (
                        format!(
                            "broken legs now {legs_text}; mapped policy {name} unusable ({reason}); keeping {:?} until it appears",
                            self.active_name()
                        ),
                        false,
                    )
                }
            },
        };
        Outcome {
            success: true,
            message,
            active_policy: self.active_name().to_string(),
            policy_changed,
            faults_changed: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cpg_rbf::{ControllerKind, Encoding, NetworkSettings};

    fn model(name: &str) -> RobotModel {
        RobotModel::load_by_name(name).unwrap()
    }

    fn s(v: &[&str]) -> Vec<String> {
        v.iter().map(|x| x.to_string()).collect()
    }

    fn legs(v: &[&str]) -> LegSet {
        v.iter().map(|x| x.to_string()).collect()
    }

    /// A library folder with morf_indirect, morf_d_semi_indirect and a laikago policy.
    fn library() -> (tempfile::TempDir, ManagerCore) {
        let dir = tempfile::tempdir().unwrap();
        let n = NetworkSettings::default();
        let morf = model("morf").spec;
        let morf_d = model("morf_d").spec;
        let laikago = model("laikago").spec;
        Policy::random(
            &morf,
            ControllerKind::CpgRbf,
            Encoding::Indirect,
            n,
            0.01,
            1,
        )
        .save(dir.path().join("morf_indirect.yaml"))
        .unwrap();
        Policy::random(
            &morf_d,
            ControllerKind::CpgRbf,
            Encoding::SemiIndirect,
            n,
            0.01,
            2,
        )
        .save(dir.path().join("morf_d_semi_indirect.yaml"))
        .unwrap();
        Policy::random(
            &laikago,
            ControllerKind::CpgRbf,
            Encoding::Indirect,
            n,
            0.01,
            3,
        )
        .save(dir.path().join("laikago_indirect.yaml"))
        .unwrap();
        let alpha = model("alpha").spec;
        Policy::random(
            &alpha,
            ControllerKind::CpgRbf,
            Encoding::Indirect,
            n,
            0.01,
            4,
        )
        .save(dir.path().join("alpha_indirect.yaml"))
        .unwrap();
        let map = FaultMap::parse(
            &s(&[
                "none=morf_indirect",
                "R2=morf_d_semi_indirect",
                "L2,R2=not_trained_yet",
            ]),
            &morf,
        )
        .unwrap();
        let mut lib = PolicyLibrary::new(dir.path());
        lib.scan();
        (dir, ManagerCore::new(model("morf"), lib, map))
    }

    #[test]
    fn starts_on_the_healthy_policy_of_the_fault_map() {
        let (_d, mut m) = library();
        let o = m.start("");
        assert!(o.success && o.policy_changed, "{o:?}");
        assert_eq!(m.active_name(), "morf_indirect");
        let l = m.list();
        assert_eq!(
            l.names,
            [
                "alpha_indirect",
                "laikago_indirect",
                "morf_d_semi_indirect",
                "morf_indirect"
            ]
        );
        assert_eq!(l.robots, ["alpha", "laikago", "morf_d", "morf"]);
        assert_eq!(
            l.encodings,
            ["indirect", "indirect", "semi_indirect", "indirect"]
        );
        assert_eq!(l.active_policy, "morf_indirect");
    }

    #[test]
    fn every_bad_swap_is_refused_and_changes_nothing() {
        let (_d, mut m) = library();
        m.start("");
        for (name, want) in [
            ("", "empty"),
            ("  ", "empty"),
            ("nope", "no policy `nope`"),
            ("laikago_indirect", "robot laikago"),
            // Alpha's joints have MORF's names: it ran on MORF before.
            ("alpha_indirect", "not robot morf"),
        ] {
            let o = m.swap(name);
            assert!(!o.success, "{name}: {o:?}");
            assert!(o.message.contains(want), "{name}: {}", o.message);
            assert_eq!(o.active_policy, "morf_indirect");
            assert!(!o.policy_changed && !o.faults_changed);
            assert_eq!(m.active_name(), "morf_indirect");
        }
        // A huge name is refused without quoting it back (the reply stays small).
        let huge = "x".repeat(1_000_000);
        let o = m.swap(&huge);
        assert!(o.message.len() < 300, "{} bytes", o.message.len());
        assert!(!o.success, "{}", o.message);
        assert!(o.message.contains("longer than 255 bytes"), "{}", o.message);
        assert_eq!(m.active_name(), "morf_indirect");
        let o = m.swap("morf_d_semi_indirect");
        assert!(o.success && o.policy_changed, "{o:?}");
        let o = m.swap("morf_d_semi_indirect");
        assert!(o.success && !o.policy_changed, "{o:?}");
    }

    #[test]
    fn leg_faults_swap_to_the_mapped_policy_and_back() {
        let (_d, mut m) = library();
        m.start("");
        let o = m.set_leg_fault(&s(&["R2"]), true, FaultSource::Service);
        assert!(o.success && o.policy_changed && o.faults_changed, "{o:?}");
        assert_eq!(m.active_name(), "morf_d_semi_indirect");
        assert_eq!(m.broken_legs(), ["R2".to_string()].into());
        let o = m.set_leg_fault(&s(&["R2"]), true, FaultSource::Service);
        assert!(o.success && !o.faults_changed && !o.policy_changed, "{o:?}");
        let o = m.set_leg_fault(&s(&["R2"]), false, FaultSource::Service);
        assert!(o.success && o.policy_changed, "{o:?}");
        assert_eq!(m.active_name(), "morf_indirect");
        assert!(m.broken_legs().is_empty());
    }

    #[test]
    fn bad_leg_fault_requests_are_refused_and_change_nothing() {
        let (_d, mut m) = library();
        m.start("");
        m.set_leg_fault(&s(&["R2"]), true, FaultSource::Service);
        let huge = vec!["L".repeat(1_000_000)];
        let many = vec!["R2".to_string(); 65];
        for legs in [s(&[]), s(&[""]), s(&["R2", "X9"]), s(&["l2"]), huge, many] {
            for broken in [true, false] {
                let o = m.set_leg_fault(&legs, broken, FaultSource::Service);
                assert!(!o.success, "{}", o.message);
                assert!(o.message.len() < 300, "{} bytes", o.message.len());
                assert_eq!(m.broken_legs(), ["R2".to_string()].into(), "{legs:?}");
                assert_eq!(m.active_name(), "morf_d_semi_indirect");
            }
        }
    }

    #[test]
    fn an_unmapped_fault_set_keeps_the_policy_and_says_so() {
        let (_d, mut m) = library();
        m.start("");
        let o = m.set_leg_fault(&s(&["L1"]), true, FaultSource::Service);
        assert!(o.success && o.faults_changed && !o.policy_changed, "{o:?}");
        assert!(o.message.contains("no policy mapped"), "{}", o.message);
        assert_eq!(m.active_name(), "morf_indirect");
    }

    #[test]
    fn a_mapped_policy_not_trained_yet_becomes_active_when_it_appears() {
        let (dir, mut m) = library();
        m.start("");
        m.set_leg_fault(&s(&["R2", "L2"]), true, FaultSource::Service);
        assert_eq!(m.pending(), Some("not_trained_yet"));
        assert_eq!(m.active_name(), "morf_indirect");
        assert_eq!(m.rescan().1, None, "nothing appeared");
        let spec = model("morf").spec;
        Policy::initial(
            &spec,
            ControllerKind::CpgRbf,
            Encoding::Direct,
            NetworkSettings::default(),
        )
        .save(dir.path().join("not_trained_yet.yaml"))
        .unwrap();
        let (report, outcome) = m.rescan();
        assert_eq!(report.added, ["not_trained_yet"]);
        assert!(outcome.is_some_and(|o| o.policy_changed));
        assert_eq!(m.active_name(), "not_trained_yet");
        assert_eq!(m.pending(), None);
    }

    #[test]
    fn an_initial_policy_missing_at_start_becomes_active_when_it_appears() {
        let dir = tempfile::tempdir().unwrap();
        let spec = model("morf").spec;
        let map = FaultMap::parse(&s(&["none=morf_indirect"]), &spec).unwrap();
        let mut m = ManagerCore::new(model("morf"), PolicyLibrary::new(dir.path()), map);
        m.rescan();
        let o = m.start("");
        assert!(!o.success, "{o:?}");
        assert_eq!(m.active_name(), "");
        Policy::initial(
            &spec,
            ControllerKind::CpgRbf,
            Encoding::Indirect,
            NetworkSettings::default(),
        )
        .save(dir.path().join("morf_indirect.yaml"))
        .unwrap();
        let (_, o) = m.rescan();
        assert!(o.is_some_and(|o| o.success && o.policy_changed));
        assert_eq!(m.active_name(), "morf_indirect");
    }

    #[test]
    fn servo_ok_clears_only_servo_faults_and_topic_sets_replace() {
        let (_d, mut m) = library();
        m.start("");
        m.set_leg_fault(&s(&["R2"]), true, FaultSource::ServoError);
        m.set_leg_fault(&s(&["L1"]), true, FaultSource::Service);
        assert!(
            m.clear_servo_faults(&s(&["L1"])).is_none(),
            "L1 was not a servo fault"
        );
        let o = m.clear_servo_faults(&s(&["R2"])).expect("R2 cleared");
        assert!(o.faults_changed);
        assert_eq!(m.broken_legs(), legs(&["L1"]));
        // A bridge's leg_faults sample speaks for its source only: {R2} from servo_error
        // adds R2, L1 (declared on the service) stays broken.
        let o = m.set_broken_legs(&s(&["R2"]), FaultSource::ServoError);
        assert!(o.success && o.faults_changed, "{o:?}");
        assert_eq!(m.broken_legs(), legs(&["L1", "R2"]));
        let o = m.set_leg_fault(&s(&["L1"]), false, FaultSource::Service);
        assert!(o.success && !o.policy_changed, "{o:?}");
        assert_eq!(m.active_name(), "morf_d_semi_indirect");
        let o = m.set_broken_legs(&s(&["R2", "Q"]), FaultSource::Topic);
        assert!(!o.success);
        assert_eq!(m.broken_legs(), legs(&["R2"]));
        // "No servo errors" recovers what servo errors broke.
        let o = m.set_broken_legs(&[], FaultSource::ServoError);
        assert!(o.success && o.policy_changed, "{o:?}");
        assert_eq!(m.active_name(), "morf_indirect");
    }

    /// policy_manager restarted while R2 was broken: it forgot the fault and ran the healthy
    /// policy on the broken robot. The saved state brings both back; a bad one changes
    /// nothing.
    #[test]
    fn a_saved_state_is_resumed_and_a_bad_one_is_refused() {
        let (_d, mut m) = library();
        m.start("");
        m.set_leg_fault(&s(&["R2"]), true, FaultSource::JointTracking);
        let saved = m.saved_state();
        assert_eq!(saved.active_policy, "morf_d_semi_indirect");
        let (_d2, mut fresh) = library();
        fresh.start("");
        let o = fresh.restore(&saved);
        assert!(o.success && o.policy_changed && o.faults_changed, "{o:?}");
        assert_eq!(fresh.active_name(), "morf_d_semi_indirect");
        assert_eq!(
            fresh.broken_by().get("R2"),
            Some(&FaultSource::JointTracking)
        );
        let mut bad = saved.clone();
        bad.broken_legs.insert("X9".into(), "service".into());
        let (_d3, mut other) = library();
        other.start("");
        let o = other.restore(&bad);
        assert!(!o.success && !o.policy_changed, "{o:?}");
        assert_eq!(other.active_name(), "morf_indirect");
        assert!(other.broken_legs().is_empty());
    }
}
