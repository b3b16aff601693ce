//! Golden packet vectors: the bytes the bridge's library puts on the wire (captured by the
//! emulator on the pty) equal those of the official ROBOTIS SDK (or, for byte stuffing,
//! the protocol spec), committed in tests/fixtures/dynamixel_golden.json by
//! tests/python/dynamixel_golden.py.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use dynamixel_bridge::port;
use serde_json::Value;
use servo_bus_emulator::{Emulator, EmulatorConfig, protocol};

fn fixture_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/dynamixel_golden.json")
}

fn fixture() -> Value {
    let text = std::fs::read_to_string(fixture_path()).expect("read fixture");
    serde_json::from_str(&text).expect("fixture is JSON")
}

fn unhex(s: &str) -> Vec<u8> {
    s.split_whitespace()
        .map(|b| u8::from_str_radix(b, 16).expect("hex byte"))
        .collect()
}

fn u(v: &Value, k: &str) -> u64 {
    v[k].as_u64().unwrap_or_else(|| panic!("op field {k}"))
}

/// Runs one fixture operation through the bridge's library.
fn run(bus: &mut port::DxlBus, op: &Value) {
    let id = || u(op, "id") as u8;
    match op["kind"].as_str().expect("kind") {
        "ping" => {
            let _ = bus.ping(id());
        }
        "read" => {
            let _ = bus.read(id(), u(op, "address") as u16, u(op, "len") as u16);
        }
        "write_u8" => {
            let _ = bus.write_u8(id(), u(op, "address") as u16, u(op, "value") as u8);
        }
        "write_u32" => {
            let _ = bus.write_u32(id(), u(op, "address") as u16, u(op, "value") as u32);
        }
        "reboot" => {
            let _ = bus.reboot(id());
        }
        "sync_write_u32" => {
            let values: Vec<(u8, u32)> = op["values"]
                .as_array()
                .expect("values")
                .iter()
                .map(|p| {
                    (
                        p[0].as_u64().expect("id") as u8,
                        p[1].as_u64().expect("value") as u32,
                    )
                })
                .collect();
            port::sync_write_u32(bus, u(op, "address") as u16, &values).expect("sync write");
        }
        "sync_read" => {
            let ids: Vec<u8> = op["ids"]
                .as_array()
                .expect("ids")
                .iter()
                .map(|v| v.as_u64().expect("id") as u8)
                .collect();
            port::sync_read_accounted(bus, &ids, u(op, "address") as u16, u(op, "len") as u16, 0)
                .expect("sync read");
        }
        other => panic!("unknown op {other}"),
    }
}

#[test]
fn bytes_on_the_pty_match_the_golden_vectors() {
    let mut ids = common::morf_ids();
    ids.push(1);
    let emu = Emulator::spawn(EmulatorConfig::xm430_w350(ids)).expect("emulator");
    let mut bus = port::open(emu.path(), 1_000_000).expect("open");
    let f = fixture();
    let packets = f["packets"].as_array().expect("packets");
    assert!(packets.len() >= 8, "fixture has {} packets", packets.len());
    for p in packets {
        let name = p["name"].as_str().expect("name");
        let expected = unhex(p["expected_hex"].as_str().expect("expected_hex"));
        emu.clear_log();
        run(&mut bus, &p["op"]);
        // Instructions without a reply are taken by the emulator asynchronously.
        common::eventually(&format!("{name} was received"), || {
            !emu.received_packets().is_empty()
        });
        let got = emu.received_packets().remove(0);
        assert_eq!(
            got, expected,
            "{name}: library sent\n  {got:02x?}\nreference ({})\n  {expected:02x?}",
            p["reference"]
        );
    }
}

#[test]
fn the_stuffing_vector_differs_from_the_sdk_as_documented() {
    //! SDK 4.1.0 skips byte stuffing; the fixture's reference for that packet is the spec.
    let f = fixture();
    let p = f["packets"]
        .as_array()
        .expect("packets")
        .iter()
        .find(|p| p["name"] == "write_needing_byte_stuffing")
        .expect("stuffing packet");
    let sdk = unhex(p["sdk_hex"].as_str().expect("sdk"));
    let spec = unhex(p["expected_hex"].as_str().expect("expected"));
    assert_eq!(spec.len(), sdk.len() + 1, "one stuffing byte");
    assert!(spec.windows(4).any(|w| w == [0xFF, 0xFF, 0xFD, 0xFD]));
    // The emulator's independent encoder agrees with the spec.
    let params = [0x74, 0x00, 0xFF, 0xFF, 0xFD, 0x00];
    assert_eq!(
        protocol::encode_instruction(1, protocol::instruction::WRITE, &params),
        spec
    );
}

#[test]
fn golden_fixture_is_what_the_sdk_produces_now() {
    //! Regenerates the vectors with the ROBOTIS SDK and compares. Needs python3 with
    //! `pip install -r tests/python/dynamixel_requirements.txt`; fails (not skips) without.
    let script = cpg_rbf::workspace_root().join("tests/python/dynamixel_golden.py");
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let out = Command::new(&python)
        .arg(&script)
        .arg("--print")
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run {python} {}: {e}; install python3",
                script.display()
            )
        });
    assert!(
        out.status.success(),
        "the ROBOTIS SDK could not regenerate the golden packets (exit {:?}): {}\n\
         install it with: pip install -r tests/python/dynamixel_requirements.txt",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    let now: Value = serde_json::from_slice(&out.stdout).expect("script prints JSON");
    assert_eq!(
        now,
        fixture(),
        "the SDK now produces other bytes than tests/fixtures/dynamixel_golden.json: \
         run python3 tests/python/dynamixel_golden.py --write and review the diff"
    );
}
