#!/usr/bin/env python3
"""Golden Dynamixel Protocol 2.0 packets from the official ROBOTIS SDK (PyPI dynamixel-sdk).

The SDK writes to a fake port that captures the bytes (nothing is opened). Each packet is
stored with the operation that produced it, so that the Rust test
nodes/hardware/dynamixel_bridge/tests/golden.rs can run the same operation through the bridge's
library (dynamixel2) on the servo-bus emulator and compare the bytes on the pty.

Byte stuffing: SDK 4.1.0 computes the stuffed packet in addStuffing() but txPacket()
ignores the result, so it sends FF FF FD unstuffed. For the packet that needs stuffing the
reference is therefore the protocol specification (e-manual, Protocol 2.0, "Byte
Stuffing": after FF FF FD in the instruction/parameter field insert FD; LENGTH and CRC
cover the stuffed packet), applied here to the SDK's packet; the SDK's own bytes are kept
as "sdk_hex" to document the difference.

Usage:
  python3 tests/python/dynamixel_golden.py --write   # regenerate the committed fixture
  python3 tests/python/dynamixel_golden.py --check   # compare with the fixture (exit 1 if not)
  python3 tests/python/dynamixel_golden.py --print   # print the JSON to stdout
Needs: pip install -r tests/python/dynamixel_requirements.txt
"""

import argparse
import json
import pathlib
import sys

FIXTURE = (pathlib.Path(__file__).resolve().parents[2]
           / "nodes" / "dynamixel_bridge" / "tests" / "fixtures" / "dynamixel_golden.json")

try:
    import importlib.metadata as metadata

    import dynamixel_sdk as sdk
except ImportError as e:  # pragma: no cover - the message is the point
    sys.stderr.write(
        "dynamixel_golden.py: the ROBOTIS SDK is not installed ({}).\n"
        "Install it with: pip install -r tests/python/dynamixel_requirements.txt\n".format(e))
    sys.exit(2)


class CapturePort:
    """Just enough of dynamixel_sdk.PortHandler for the packet handler: captures writes,
    never receives anything (every reply times out at once)."""

    def __init__(self):
        self.is_using = False
        self.captured = []

    def clearPort(self):
        pass

    def writePort(self, packet):
        self.captured.append(bytes(packet))
        return len(packet)

    def readPort(self, length):
        return []

    def setPacketTimeout(self, packet_length):
        pass

    def setPacketTimeoutMillis(self, msec):
        pass

    def isPacketTimeout(self):
        return True

    def getBaudRate(self):
        return 1000000


MORF_IDS = [leg * 10 + joint for leg in range(1, 7) for joint in range(1, 4)]


def hexs(b):
    return " ".join("{:02x}".format(x) for x in b)


def spec_stuffed(packet, ph):
    """Byte stuffing per the protocol spec, on an unstuffed SDK packet."""
    body = list(packet[7:-2])  # instruction + parameters
    out = []
    for x in body:
        out.append(x)
        if len(out) >= 3 and out[-3:] == [0xFF, 0xFF, 0xFD]:
            out.append(0xFD)
    length = len(out) + 2
    p = list(packet[:5]) + [length & 0xFF, length >> 8] + out
    crc = ph.updateCRC(0, p, len(p))
    return bytes(p + [crc & 0xFF, crc >> 8])


def generate():
    ph = sdk.PacketHandler(2.0)
    packets = []

    def capture(name, description, op, run, stuffing=False):
        port = CapturePort()
        run(port)
        assert len(port.captured) == 1, (name, port.captured)
        sdk_bytes = port.captured[0]
        entry = {"name": name, "description": description, "op": op, "sdk_hex": hexs(sdk_bytes)}
        if stuffing:
            entry["expected_hex"] = hexs(spec_stuffed(sdk_bytes, ph))
            entry["reference"] = "protocol spec (SDK 4.1.0 skips byte stuffing)"
        else:
            entry["expected_hex"] = entry["sdk_hex"]
            entry["reference"] = "dynamixel-sdk"
        packets.append(entry)

    capture("ping", "PING servo 1",
            {"kind": "ping", "id": 1},
            lambda port: ph.ping(port, 1))
    capture("read_present_position", "READ 4 bytes at 132 (Present Position) of servo 11",
            {"kind": "read", "id": 11, "address": 132, "len": 4},
            lambda port: ph.readTx(port, 11, 132, 4))
    capture("write_torque_enable", "WRITE 1 byte at 64 (Torque Enable) = 1 to servo 23",
            {"kind": "write_u8", "id": 23, "address": 64, "value": 1},
            lambda port: ph.write1ByteTxOnly(port, 23, 64, 1))
    capture("write_goal_position", "WRITE 4 bytes at 116 (Goal Position) = 3000 to servo 42",
            {"kind": "write_u32", "id": 42, "address": 116, "value": 3000},
            lambda port: ph.write4ByteTxOnly(port, 42, 116, 3000))
    capture("reboot", "REBOOT servo 53",
            {"kind": "reboot", "id": 53},
            lambda port: ph.reboot(port, 53))

    goals = {i: 2048 + 37 * k - 300 for k, i in enumerate(MORF_IDS)}

    def sync_write(port):
        g = sdk.GroupSyncWrite(port, ph, 116, 4)
        for i in MORF_IDS:
            v = goals[i]
            assert g.addParam(i, [v & 0xFF, (v >> 8) & 0xFF, (v >> 16) & 0xFF, (v >> 24) & 0xFF])
        g.txPacket()

    capture("sync_write_goal_position_18", "SYNC_WRITE 4 bytes at 116 to MORF's 18 servos",
            {"kind": "sync_write_u32", "address": 116,
             "values": [[i, goals[i]] for i in MORF_IDS]},
            sync_write)

    def sync_read(port, address, length):
        g = sdk.GroupSyncRead(port, ph, address, length)
        for i in MORF_IDS:
            assert g.addParam(i)
        g.txPacket()

    capture("sync_read_present_position_18", "SYNC_READ 4 bytes at 132 from MORF's 18 servos",
            {"kind": "sync_read", "address": 132, "len": 4, "ids": MORF_IDS},
            lambda port: sync_read(port, 132, 4))
    capture("sync_read_status_18", "SYNC_READ 7 bytes at 64 (Torque Enable..Hardware Error) from 18 servos",
            {"kind": "sync_read", "address": 64, "len": 7, "ids": MORF_IDS},
            lambda port: sync_read(port, 64, 7))
    # 0x00FDFFFF little endian is FF FF FD 00: the parameter field holds the header pattern.
    capture("write_needing_byte_stuffing", "WRITE 4 bytes at 116 = 0x00FDFFFF to servo 1 (FF FF FD in the parameters)",
            {"kind": "write_u32", "id": 1, "address": 116, "value": 0x00FDFFFF},
            lambda port: ph.write4ByteTxOnly(port, 1, 116, 0x00FDFFFF),
            stuffing=True)

    return {
        "generator": "tests/python/dynamixel_golden.py",
        "sdk": "dynamixel-sdk " + metadata.version("dynamixel-sdk"),
        "packets": packets,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--write", action="store_true", help="write the fixture")
    g.add_argument("--print", action="store_true", help="print the JSON")
    g.add_argument("--check", action="store_true", help="compare with the fixture (default)")
    args = ap.parse_args()
    text = json.dumps(generate(), indent=2) + "\n"
    if args.write:
        FIXTURE.parent.mkdir(parents=True, exist_ok=True)
        FIXTURE.write_text(text)
        print("wrote", FIXTURE)
    elif args.print:
        sys.stdout.write(text)
    else:
        old = FIXTURE.read_text() if FIXTURE.exists() else ""
        if old != text:
            sys.stderr.write("dynamixel_golden.py: {} differs from what the SDK produces now; "
                             "run with --write and review the diff\n".format(FIXTURE))
            sys.exit(1)
        print("golden packets match the SDK")


if __name__ == "__main__":
    main()
