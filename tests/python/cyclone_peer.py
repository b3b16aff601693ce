#!/usr/bin/env python3
"""An Eclipse Cyclone DDS peer that speaks ROS 2 the way rmw_cyclonedds_cpp does.

Used by the Rust integration tests (nodes/ros/ros_glue/tests/) as an independent ROS 2 peer:
the message types are built at run time from the repository's .msg/.srv definitions
(msgs/msg, msgs/srv, msgs/tests/reference: the same files rosidl checks), not from the
Rust code, and encoded by Cyclone's own CDR (XCDR1, as ROS 2 uses).

ROS 2 mapping, as rmw_cyclonedds_cpp does it:
  topic /x            -> DDS topic rt/x, type pkg::msg::dds_::Name_
  service /s          -> rq/sRequest (pkg::srv::dds_::Name_Request_) and rr/sReply
                         (..._Response_), each sample prefixed by a 16-byte header
                         (uint64 client guid, int64 sequence number)

Sub-commands (all print one JSON object per line on stdout, flushed; diagnostics on stderr):
  sub TOPIC TYPE    print received samples      {"sample": {...}}
  pub TOPIC TYPE J  publish sample J (JSON) --count times at --rate Hz
  clock             publish rosgraph_msgs/Clock on /clock from --start-s by --step-s
  call SRV TYPE J   call a service once, print  {"response": {...}}; a list J is called
                    element by element (sequence numbers 1, 2, ...) by the same client
  serve SRV TYPE J  answer --count requests with response J, --copy REQ:RESP copying a
                    request field into the response; print {"request": {...}} for each
  echo IN OUT TYPE  republish every sample of IN on OUT (latency benchmark)
A JSON argument J starting with @ is read from that file (1 MB samples do not fit in argv).
Every command first prints {"ready": true} once its endpoints exist (for `call`: once the
server is matched). Exit codes: 0 done, 3 timed out, 2 bad usage or types.

Discovery is pinned to loopback (CYCLONEDDS_URI semantics: NetworkInterface lo, no
multicast, peer 127.0.0.1, ParticipantIndex auto) unless --config-from-env is given.
"""

import argparse
import dataclasses
import json
import os
import random
import re
import sys
import time

from cyclonedds.core import Listener, Qos, Policy  # noqa: F401
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.idl import IdlStruct, make_idl_struct
from cyclonedds.idl import types as t
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
DEFAULT_ROOTS = [
    os.path.join(REPO, "msgs"),
    os.path.join(REPO, "msgs", "tests", "reference"),
]

LOOPBACK_CONFIG = """<?xml version="1.0" encoding="UTF-8" ?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
"""

PRIMITIVES = {
    "bool": bool,
    "byte": t.uint8,
    "char": t.uint8,
    "int8": t.int8,
    "uint8": t.uint8,
    "int16": t.int16,
    "uint16": t.uint16,
    "int32": t.int32,
    "uint32": t.uint32,
    "int64": t.int64,
    "uint64": t.uint64,
    "float32": t.float32,
    "float64": t.float64,
    "string": str,
}

FILLER = "structure_needs_at_least_one_member"


class UsageError(Exception):
    pass


# ---------------------------------------------------------------------------------------
# Types from .msg/.srv definitions


def parse_fields(text):
    """(type, array, name) triples of a .msg section; constants and defaults dropped."""
    fields = []
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        m = re.match(r"^([A-Za-z0-9_/]+)(\[(?:<=)?(\d*)\])?\s+([A-Za-z0-9_]+)(\s*=.*|\s+.*)?$", line)
        if not m:
            raise UsageError("cannot read definition line %r" % raw)
        if m.group(5) and m.group(5).lstrip().startswith("="):
            continue  # a constant
        array = None
        if m.group(2):
            # T[N] is an array; T[] and T[<=N] are sequences (the same on the wire).
            fixed = m.group(3) and "<=" not in m.group(2)
            array = int(m.group(3)) if fixed else "sequence"
        fields.append((m.group(1), array, m.group(4)))
    return fields


class TypeLibrary:
    """Builds Cyclone IdlStruct classes from ROS 2 definitions, by full ROS name."""

    def __init__(self, roots):
        self.roots = roots
        self.cache = {}

    def _find(self, pkg, kind, name):
        ext = {"msg": ".msg", "srv": ".srv", "action": ".action"}[kind]
        for root in self.roots:
            folder = os.path.join(root, kind) if package_of(root) == pkg else os.path.join(root, pkg, kind)
            path = os.path.join(folder, name + ext)
            if os.path.exists(path):
                return path
        raise UsageError("no definition of %s/%s/%s under %s" % (pkg, kind, name, self.roots))

    def sections(self, full):
        pkg, kind, name = split_type(full)
        path = self._find(pkg, kind, name)
        with open(path) as f:
            return pkg, [parse_fields(s) for s in re.split(r"^---\s*$", f.read(), flags=re.M)]

    def message(self, full):
        """IdlStruct for pkg/msg/Name."""
        return self._struct(full, None)

    def service(self, full):
        """(Request, Response) IdlStructs with the Cyclone 16-byte request header."""
        pkg, kind, name = split_type(full)
        if kind != "srv":
            raise UsageError("%s is not a service type" % full)
        return (
            self._struct(full, 0, header=True, dds_name="%s::srv::dds_::%s_Request_" % (pkg, name)),
            self._struct(full, 1, header=True, dds_name="%s::srv::dds_::%s_Response_" % (pkg, name)),
        )

    def _struct(self, full, section, header=False, dds_name=None):
        key = (full, section, header)
        if key in self.cache:
            return self.cache[key]
        pkg, kind, name = split_type(full)
        own_pkg, sections = self.sections(full)
        fields = sections[0 if section is None else section]
        annotations = {}
        if header:
            annotations["_rq_guid"] = t.uint64
            annotations["_rq_seq"] = t.int64
        if not fields:
            annotations[FILLER] = t.uint8
        for ftype, array, fname in fields:
            if ftype in PRIMITIVES:
                base = PRIMITIVES[ftype]
            else:
                base = self.message(nested_name(ftype, own_pkg))
            if array is None:
                annotations[fname] = base
            elif array == "sequence":
                annotations[fname] = t.sequence[base]
            else:
                annotations[fname] = t.array[base, array]
        suffix = "" if section is None else ("_Request" if section == 0 else "_Response")
        typename = dds_name or "%s::%s::dds_::%s_" % (pkg, kind, name)
        cls = make_idl_struct(
            re.sub(r"\W", "_", full) + suffix + ("_hdr" if header else ""), typename, annotations
        )
        self.cache[key] = cls
        return cls


def package_of(root):
    xml = os.path.join(root, "package.xml")
    if os.path.exists(xml):
        m = re.search(r"<name>\s*([^<\s]+)\s*</name>", open(xml).read())
        return m.group(1) if m else None
    return None


def split_type(full):
    parts = full.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3:
        raise UsageError("type %r is not pkg/kind/Name" % full)
    return parts


def nested_name(ftype, own_pkg):
    if "/" in ftype:
        pkg, name = ftype.split("/", 1)
    else:
        pkg, name = own_pkg, ftype
    return "%s/msg/%s" % (pkg, name)


# ---------------------------------------------------------------------------------------
# JSON <-> IdlStruct


def to_json(value):
    if dataclasses.is_dataclass(value):
        return {
            f.name: to_json(getattr(value, f.name))
            for f in dataclasses.fields(value)
            if not f.name.startswith("_rq_")
        }
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, float) and value != value:
        return "NaN"
    return value


def from_json(cls, data, extra=None):
    """Builds cls from a dict; missing fields get zero values."""
    kwargs = dict(extra or {})
    hints = cls.__annotations__
    data = dict(data or {})
    for fname, ftype in hints.items():
        if fname in kwargs:
            continue
        kwargs[fname] = value_from_json(ftype, data.pop(fname, None))
    if data:
        raise UsageError("unknown fields for %s: %s" % (cls.__name__, sorted(data)))
    return cls(**kwargs)


def value_from_json(ftype, v):
    meta = getattr(ftype, "__metadata__", None)
    if meta:  # typing.Annotated, as cyclonedds.idl.types builds them
        holder = meta[0]
        kind = type(holder).__name__
        if kind == "sequence":
            return [value_from_json(holder.subtype, x) for x in (v or [])]
        if kind == "array":
            vals = list(v) if v is not None else []
            vals += [None] * (holder.length - len(vals))
            return [value_from_json(holder.subtype, x) for x in vals[: holder.length]]
        return value_from_json(ftype.__origin__, v)
    if isinstance(ftype, type) and issubclass(ftype, IdlStruct):
        return from_json(ftype, v)
    if ftype is str:
        return "" if v is None else str(v)
    if ftype is bool:
        return bool(v)
    if ftype is float:
        return float("nan") if v == "NaN" else float(v or 0)
    if ftype is int:
        return int(v or 0)
    raise UsageError("cannot build a %r from JSON" % (ftype,))


# ---------------------------------------------------------------------------------------
# Entities


def qos_of(args, reliable_default=True, depth_default=10):
    reliable = reliable_default if args.reliability is None else args.reliability == "reliable"
    policies = [
        Policy.Reliability.Reliable(duration(seconds=1))
        if reliable
        else Policy.Reliability.BestEffort,
        Policy.Durability.TransientLocal
        if args.durability == "transient_local"
        else Policy.Durability.Volatile,
        Policy.History.KeepLast(args.depth or depth_default),
        # ROS 2 and rustdds speak XCDR1 only.
        Policy.DataRepresentation(use_cdrv0_representation=True),
    ]
    return Qos(*policies)


def dds_topic_name(kind, ros_name, suffix=""):
    if not ros_name.startswith("/"):
        raise UsageError("give an absolute ROS name, not %r" % ros_name)
    return "%s%s%s" % (kind, ros_name, suffix)


def load_json(arg):
    """The JSON of a command-line argument, or of the file it names after an @."""
    if arg.startswith("@"):
        with open(arg[1:]) as f:
            return json.load(f)
    return json.loads(arg)


def emit(obj):
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


def make_participant(args):
    domain = None
    if not args.config_from_env:
        domain = Domain(args.domain, LOOPBACK_CONFIG)
    return domain, DomainParticipant(args.domain)


def wait_matched(get_matched, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if get_matched():
            return True
        time.sleep(0.01)
    sys.stderr.write("cyclone_peer: timed out after %.1f s waiting for %s\n" % (timeout_s, what))
    return False


def cmd_sub(args, lib):
    _domain, dp = make_participant(args)
    cls = lib.message(args.type)
    topic = Topic(dp, dds_topic_name("rt", args.topic), cls, qos=qos_of(args))
    reader = DataReader(dp, topic, qos=qos_of(args))
    emit({"ready": True})
    got = 0
    deadline = time.monotonic() + args.timeout
    while got < args.count:
        left = deadline - time.monotonic()
        if left <= 0:
            sys.stderr.write(
                "cyclone_peer: sub %s: %d of %d samples after %.1f s\n"
                % (args.topic, got, args.count, args.timeout)
            )
            return 3
        for sample in reader.take(N=100):
            emit({"sample": to_json(sample)})
            got += 1
            if got >= args.count:
                break
        time.sleep(0.002)
    return 0


def cmd_pub(args, lib):
    _domain, dp = make_participant(args)
    cls = lib.message(args.type)
    topic = Topic(dp, dds_topic_name("rt", args.topic), cls, qos=qos_of(args))
    writer = DataWriter(dp, topic, qos=qos_of(args))
    sample = from_json(cls, load_json(args.json))
    if args.wait_matched and not wait_matched(
        writer.get_matched_subscriptions, args.timeout, "a subscriber on %s" % args.topic
    ):
        return 3
    emit({"ready": True})
    for _ in range(args.count):
        writer.write(sample)
        time.sleep(1.0 / args.rate)
    time.sleep(args.linger)
    return 0


def cmd_clock(args, lib):
    _domain, dp = make_participant(args)
    cls = lib.message("rosgraph_msgs/msg/Clock")
    time_cls = lib.message("builtin_interfaces/msg/Time")
    args.reliability = args.reliability or "best_effort"
    topic = Topic(dp, dds_topic_name("rt", args.topic), cls, qos=qos_of(args, False, 1))
    writer = DataWriter(dp, topic, qos=qos_of(args, False, 1))
    emit({"ready": True})
    nanos = int(round(args.start_s * 1e9))
    step = int(round(args.step_s * 1e9))
    for _ in range(args.count):
        writer.write(cls(clock=time_cls(sec=nanos // 1_000_000_000, nanosec=nanos % 1_000_000_000)))
        nanos += step
        time.sleep(1.0 / args.rate)
    return 0


def service_topics(args, lib):
    """The domain, participant, request and reply types, QoS and the request (rq) and reply
    (rr) topics of service args.service of type args.type, named as rmw_cyclonedds names
    them. The caller keeps the domain alive: once it is collected, its entities fail."""
    domain, dp = make_participant(args)
    req_cls, resp_cls = lib.service(args.type)
    qos = qos_of(args)
    rq_topic = Topic(dp, dds_topic_name("rq", args.service, "Request"), req_cls, qos=qos)
    rr_topic = Topic(dp, dds_topic_name("rr", args.service, "Reply"), resp_cls, qos=qos)
    return domain, dp, req_cls, resp_cls, qos, rq_topic, rr_topic


def cmd_call(args, lib):
    _domain, dp, req_cls, resp_cls, qos, rq_topic, rr_topic = service_topics(args, lib)
    writer = DataWriter(dp, rq_topic, qos=qos)
    reader = DataReader(dp, rr_topic, qos=qos)
    if not wait_matched(
        lambda: writer.get_matched_subscriptions() and reader.get_matched_publications(),
        args.timeout,
        "the server of %s" % args.service,
    ):
        return 3
    emit({"ready": True})
    guid = random.getrandbits(63) | 1
    bodies = load_json(args.json)
    if not isinstance(bodies, list):
        bodies = [bodies]
    for seq in range(1, args.count * len(bodies) + 1):
        body = bodies[(seq - 1) % len(bodies)]
        request = from_json(req_cls, body, {"_rq_guid": guid, "_rq_seq": seq})
        deadline = time.monotonic() + args.timeout
        # Discovery is not symmetric: our endpoints may have matched the server's before
        # the server's reply writer matched our reply reader, and a volatile reply written
        # before that match is lost. Re-send the same request (same sequence number) until
        # it is answered; the services called here are idempotent.
        next_send = 0.0
        answered = False
        while not answered:
            now = time.monotonic()
            if now > deadline:
                sys.stderr.write(
                    "cyclone_peer: no reply from %s within %.1f s\n" % (args.service, args.timeout)
                )
                return 3
            if now >= next_send:
                writer.write(request)
                next_send = now + args.resend_s
            for reply in reader.take(N=10):
                if reply._rq_guid == guid and reply._rq_seq == seq and not answered:
                    emit({"response": to_json(reply), "seq": seq})
                    answered = True
                elif reply._rq_guid != guid:
                    sys.stderr.write(
                        "cyclone_peer: reply for another client (guid %x seq %d)\n"
                        % (reply._rq_guid, reply._rq_seq)
                    )
            time.sleep(0.001)
    return 0


def cmd_serve(args, lib):
    _domain, dp, req_cls, resp_cls, qos, rq_topic, rr_topic = service_topics(args, lib)
    reader = DataReader(dp, rq_topic, qos=qos)
    writer = DataWriter(dp, rr_topic, qos=qos)
    template = load_json(args.json)
    copies = []
    for c in args.copy:
        req_field, sep, resp_field = c.partition(":")
        if not sep:
            raise UsageError("--copy wants REQ_FIELD:RESP_FIELD, not %r" % c)
        copies.append((req_field, resp_field))
    emit({"ready": True})
    answered = 0
    deadline = time.monotonic() + args.timeout
    while answered < args.count:
        if time.monotonic() > deadline:
            sys.stderr.write(
                "cyclone_peer: serve %s: %d of %d requests after %.1f s\n"
                % (args.service, answered, args.count, args.timeout)
            )
            return 3
        for request in reader.take(N=10):
            body = dict(template)
            for req_field, resp_field in copies:
                body[resp_field] = getattr(request, req_field)
            writer.write(
                from_json(resp_cls, body, {"_rq_guid": request._rq_guid, "_rq_seq": request._rq_seq})
            )
            emit({"request": to_json(request), "seq": request._rq_seq})
            answered += 1
        time.sleep(0.001)
    time.sleep(args.linger)
    return 0


def cmd_echo(args, lib):
    _domain, dp = make_participant(args)
    cls = lib.message(args.type)
    qos = qos_of(args, True, 100)
    in_topic = Topic(dp, dds_topic_name("rt", args.input), cls, qos=qos)
    out_topic = Topic(dp, dds_topic_name("rt", args.output), cls, qos=qos)
    reader = DataReader(dp, in_topic, qos=qos)
    writer = DataWriter(dp, out_topic, qos=qos)
    from cyclonedds.core import ReadCondition, ViewState, InstanceState, SampleState, WaitSet

    cond = ReadCondition(reader, ViewState.Any | InstanceState.Any | SampleState.Any)
    waitset = WaitSet(dp)
    waitset.attach(cond)
    emit({"ready": True})
    echoed = 0
    deadline = time.monotonic() + args.timeout
    while echoed < args.count and time.monotonic() < deadline:
        waitset.wait(duration(milliseconds=100))
        for sample in reader.take(N=100):
            writer.write(sample)
            echoed += 1
    emit({"echoed": echoed})
    return 0 if echoed >= args.count else 3


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "0")))
    p.add_argument("--root", action="append", default=[], help="extra definition root (after the repo's msgs/)")
    p.add_argument("--config-from-env", action="store_true", help="use CYCLONEDDS_URI, not the loopback pin")
    p.add_argument("--timeout", type=float, default=20.0, help="seconds")
    p.add_argument("--reliability", choices=["reliable", "best_effort"])
    p.add_argument("--durability", choices=["volatile", "transient_local"], default="volatile")
    p.add_argument("--depth", type=int)
    sp = p.add_subparsers(dest="cmd", required=True)

    s = sp.add_parser("sub")
    s.add_argument("topic")
    s.add_argument("type")
    s.add_argument("--count", type=int, default=1)

    s = sp.add_parser("pub")
    s.add_argument("topic")
    s.add_argument("type")
    s.add_argument("json")
    s.add_argument("--count", type=int, default=1)
    s.add_argument("--rate", type=float, default=10.0, help="Hz")
    s.add_argument("--wait-matched", action="store_true")
    s.add_argument("--linger", type=float, default=0.5, help="seconds to stay after the last sample")

    s = sp.add_parser("clock")
    s.add_argument("--topic", default="/clock")
    s.add_argument("--start-s", type=float, default=100.0)
    s.add_argument("--step-s", type=float, default=0.01)
    s.add_argument("--rate", type=float, default=100.0, help="Hz")
    s.add_argument("--count", type=int, default=1000)

    s = sp.add_parser("call")
    s.add_argument("service")
    s.add_argument("type")
    s.add_argument("json")
    s.add_argument("--count", type=int, default=1)
    s.add_argument("--resend-s", type=float, default=1.0, help="re-send an unanswered request after this many seconds")

    s = sp.add_parser("serve")
    s.add_argument("service")
    s.add_argument("type")
    s.add_argument("json")
    s.add_argument("--copy", action="append", default=[], help="REQ_FIELD:RESP_FIELD")
    s.add_argument("--count", type=int, default=1)
    s.add_argument("--linger", type=float, default=2.0, help="seconds to stay after the last reply")

    s = sp.add_parser("echo")
    s.add_argument("input")
    s.add_argument("output")
    s.add_argument("type")
    s.add_argument("--count", type=int, default=1000)

    args = p.parse_args(argv)
    lib = TypeLibrary(DEFAULT_ROOTS + args.root)
    try:
        return {
            "sub": cmd_sub,
            "pub": cmd_pub,
            "clock": cmd_clock,
            "call": cmd_call,
            "serve": cmd_serve,
            "echo": cmd_echo,
        }[args.cmd](args, lib)
    except UsageError as e:
        sys.stderr.write("cyclone_peer: %s\n" % e)
        return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
