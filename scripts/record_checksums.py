#!/usr/bin/env python3
"""Records the SHA-256 of a shipped model's files in its manifest (models/<scenario>/<algo>/manifest.json).

Usage: scripts/record_checksums.py [--add-footers] MODEL_DIR...
  e.g. scripts/record_checksums.py --add-footers models/*/*

The manifest gets one line "files": {"policy.pt": {"sha256": ..., "bytes": ...}, ...} for every file of the
directory but the manifest itself (an existing "files" line is replaced; the rest is kept as written).
`uavpursuit eval`/`demo` check policy.pt against it (docs/integrity.md). --add-footers first appends the
checksum footer (src/uavpursuit/common/integrity.h) to a policy file written before footers existed; the
payload bytes are unchanged, so the policy is the same.
"""
import hashlib
import json
import os
import sys

FOOTER_HEAD = b"\n#uavpursuit-integrity-v1 sha256="
FOOTER_SIZE = 125


def footer(payload):
    f = FOOTER_HEAD + hashlib.sha256(payload).hexdigest().encode() + b" bytes=" + b"%020d" % len(payload) + b"\n"
    assert len(f) == FOOTER_SIZE
    return f


def add_footer(path):
    data = open(path, "rb").read()
    if len(data) > FOOTER_SIZE and data[-FOOTER_SIZE:].startswith(FOOTER_HEAD):
        payload = data[:-FOOTER_SIZE]
        if data[-FOOTER_SIZE:] != footer(payload):
            sys.exit(f"{path}: corrupted (its checksum footer does not match)")
        return False
    if not (data[-22:-18] == b"PK\x05\x06" and data[-2:] == b"\0\0"):
        sys.exit(f"{path}: not a torch archive; refusing to add a footer")
    tmp = path + ".tmp.%d" % os.getpid()
    with open(tmp, "wb") as f:
        f.write(data + footer(data))
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return True


def record(model_dir, add_footers):
    manifest = os.path.join(model_dir, "manifest.json")
    text = open(manifest).read()
    json.loads(text)  # must be valid before
    policy = os.path.join(model_dir, "policy.pt")
    if add_footers and os.path.exists(policy) and add_footer(policy):
        print(f"{policy}: checksum footer added")
    files = {}
    for name in sorted(os.listdir(model_dir)):
        p = os.path.join(model_dir, name)
        if name == "manifest.json" or not os.path.isfile(p):
            continue
        data = open(p, "rb").read()
        files[name] = {"sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data)}
    lines = [l for l in text.rstrip().split("\n") if not l.startswith('  "files": ')]
    assert lines[-1] == "}", f"{manifest}: expected the manifest to end with a line '}}'"
    body = lines[:-1]
    if not body[-1].endswith(","):
        body[-1] += ","
    body.append('  "files": ' + json.dumps(files, sort_keys=True))
    out = "\n".join(body + ["}"]) + "\n"
    json.loads(out)
    with open(manifest + ".tmp", "w") as f:
        f.write(out)
    os.replace(manifest + ".tmp", manifest)
    print(f"{manifest}: recorded {', '.join(files)}")


def main():
    args = sys.argv[1:]
    add = "--add-footers" in args
    dirs = [a for a in args if a != "--add-footers"]
    if not dirs:
        sys.exit(__doc__)
    for d in dirs:
        record(d, add)


if __name__ == "__main__":
    main()
