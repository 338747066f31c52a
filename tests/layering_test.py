#!/usr/bin/env python3
"""Fails when a file includes a header from a layer above its own.

The layers, lowest first (docs/architecture.md):
  core    the geodesic engine; includes only core/
  common  what the client and the server share; includes core/ and common/
  proto   wire types and their conversions; includes core/, common/, proto/
  server  the gRPC service; includes core/, common/, proto/, server/
  client  the client library and the CLI; includes core/, common/, proto/, client/
Tests, benchmarks and fuzzers may include any layer.

Usage: layering_test.py SOURCE_DIR
       layering_test.py --self-test   (checks that a planted bad include is reported)
"""
import pathlib
import re
import sys
import tempfile

ALLOWED = {
    "core": {"core"},
    "common": {"core", "common"},
    "proto": {"core", "common", "proto"},
    "server": {"core", "common", "proto", "server"},
    "client": {"core", "common", "proto", "client"},
}
INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"/]+)/')
SUFFIXES = {".h", ".hpp", ".cc", ".cpp"}


def violations(root: pathlib.Path):
    for layer, allowed in ALLOWED.items():
        for path in sorted((root / layer).rglob("*")):
            if path.suffix not in SUFFIXES or not path.is_file():
                continue
            for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
                match = INCLUDE.match(line)
                # Only the project's folders are layers; "absl/...", "grpcpp/...",
                # "geodesic/v1/..." (generated into proto's build dir) are checked by CMake.
                if match and match.group(1) in ALLOWED and match.group(1) not in allowed:
                    yield f"{path.relative_to(root)}:{number}: {layer}/ includes {match.group(1)}/: {line.strip()}"
            # The generated proto headers belong to the proto layer.
            if layer in ("core", "common"):
                text = path.read_text(errors="replace")
                for number, line in enumerate(text.splitlines(), 1):
                    if re.match(r'^\s*#\s*include\s*"(geodesic/v1|grpc|grpcpp)/', line):
                        yield f"{path.relative_to(root)}:{number}: {layer}/ includes a transport header: {line.strip()}"


def self_test() -> int:
    """The check must fail on a tree that breaks the layering, and pass once it is fixed."""
    with tempfile.TemporaryDirectory() as tmp:
        root = pathlib.Path(tmp)
        for layer in ALLOWED:
            (root / layer).mkdir()
        (root / "core" / "a.h").write_text('#include "core/b.h"\n')
        (root / "client" / "c.cpp").write_text('#include "common/mesh_id.h"\n#include "server/x.h"\n')
        (root / "common" / "d.h").write_text('#include "proto/conversions.h"\n')
        found = list(violations(root))
        if len(found) != 2 or "client/c.cpp:2" not in found[0] + found[1]:
            print("self-test: expected 2 violations (client/c.cpp:2, common/d.h:1), got:", found)
            return 1
        (root / "client" / "c.cpp").write_text('#include "common/mesh_id.h"\n')
        (root / "common" / "d.h").write_text('#include "core/a.h"\n')
        if list(violations(root)):
            print("self-test: a clean tree was reported")
            return 1
    print("self-test passed")
    return 0


def main() -> int:
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    root = pathlib.Path(sys.argv[1])
    if not (root / "core").is_dir():
        print(f"{root} has no core/ folder", file=sys.stderr)
        return 2
    found = list(violations(root))
    for line in found:
        print(line)
    print(f"{len(found)} layering violation(s)")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
