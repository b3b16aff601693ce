#!/usr/bin/python3
"""Dump ROS 2 interface definitions as JSON, parsed by the real ROS 2 IDL parser.

Usage: rosidl_dump.py ROOT [ROOT ...]

Each ROOT is laid out like a ROS 2 share folder: either a package folder holding
package.xml and msg/ srv/ action/ (the package name is read from package.xml), or a folder
of <package>/<msg|srv|action>/<Name>.<ext>. Every definition is parsed with
rosidl_adapter.parser (Debian package python3-rosidl) and printed as one JSON document:

  {"types": {"pkg/msg/Name": {"fields": [{"name", "type", "array"}], "constants": [...]}},
   "services": {"pkg/srv/Name": ["pkg/srv/Name_Request", "pkg/srv/Name_Response"]},
   "actions": {"pkg/action/Name": ["..._Goal", "..._Result", "..._Feedback"]}}

"type" is a primitive name (byte and char reported as uint8, as on the wire) or the full
name of a nested message ("builtin_interfaces/msg/Time"); "array" is null, an integer for a
fixed-size array, or "sequence"; bounded sequences and bounded strings are reported as
errors, since the Rust types model neither. A definition rosidl rejects makes the script
exit 1 with the parser's message.
"""

import json
import os
import sys
import xml.etree.ElementTree as ET

try:
    from rosidl_adapter import parser
except ImportError as e:  # pragma: no cover - the message is the point
    sys.stderr.write(
        "rosidl_dump.py: cannot import rosidl_adapter (%s). Install the ROS 2 IDL parser: "
        "apt-get install -y python3-rosidl (and run this with /usr/bin/python3)\n" % e
    )
    sys.exit(2)

WIRE_ALIASES = {"byte": "uint8", "char": "uint8"}


def type_of(field_type, kind, own_pkg):
    if field_type.is_primitive_type():
        if getattr(field_type, "string_upper_bound", None):
            raise ValueError("bounded string %s" % field_type)
        return WIRE_ALIASES.get(field_type.type, field_type.type)
    pkg = field_type.pkg_name or own_pkg
    # Nested types are always messages, whatever file kind refers to them.
    return "%s/msg/%s" % (pkg, field_type.type)


def dump_message(msg, kind, pkg, where):
    fields = []
    for f in msg.fields:
        t = f.type
        if t.is_array and t.is_upper_bound:
            raise ValueError("%s: field %s is a bounded sequence" % (where, f.name))
        if not t.is_array:
            array = None
        elif t.array_size is None:
            array = "sequence"
        else:
            array = t.array_size
        fields.append({"name": f.name, "type": type_of(t, kind, pkg), "array": array})
    constants = [
        {"name": c.name, "type": c.type, "value": c.value}
        for c in msg.constants
    ]
    return {"fields": fields, "constants": constants, "file": where}


def package_roots(root):
    """Yield (package name, package folder) under root."""
    pkg_xml = os.path.join(root, "package.xml")
    if os.path.exists(pkg_xml):
        name = ET.parse(pkg_xml).getroot().findtext("name").strip()
        yield name, root
        return
    for entry in sorted(os.listdir(root)):
        folder = os.path.join(root, entry)
        if os.path.isdir(folder):
            yield entry, folder


def main(roots):
    out = {"types": {}, "services": {}, "actions": {}}

    def add(name, value):
        if name in out["types"]:
            raise ValueError("%s defined twice" % name)
        out["types"][name] = value

    for root in roots:
        for pkg, folder in package_roots(root):
            for kind, ext in (("msg", ".msg"), ("srv", ".srv"), ("action", ".action")):
                sub = os.path.join(folder, kind)
                if not os.path.isdir(sub):
                    continue
                for fn in sorted(os.listdir(sub)):
                    if not fn.endswith(ext):
                        continue
                    path = os.path.join(sub, fn)
                    base = "%s/%s/" % (pkg, kind)
                    if kind == "msg":
                        m = parser.parse_message_file(pkg, path)
                        add(base + m.msg_name, dump_message(m, kind, pkg, path))
                    elif kind == "srv":
                        s = parser.parse_service_file(pkg, path)
                        parts = [base + s.srv_name + "_Request", base + s.srv_name + "_Response"]
                        add(parts[0], dump_message(s.request, kind, pkg, path))
                        add(parts[1], dump_message(s.response, kind, pkg, path))
                        out["services"][base + s.srv_name] = parts
                    else:
                        a = parser.parse_action_file(pkg, path)
                        parts = [base + a.action_name + p for p in ("_Goal", "_Result", "_Feedback")]
                        for part, m in zip(parts, (a.goal, a.result, a.feedback)):
                            add(part, dump_message(m, kind, pkg, path))
                        out["actions"][base + a.action_name] = parts
    json.dump(out, sys.stdout, indent=1, sort_keys=True)
    sys.stdout.write("\n")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.stderr.write(__doc__)
        sys.exit(2)
    try:
        main(sys.argv[1:])
    except Exception as e:  # rosidl's own exceptions carry the file and line
        sys.stderr.write("rosidl_dump.py: %s: %s\n" % (type(e).__name__, e))
        sys.exit(1)
