"""Rewrites the imports protoc writes between generated Python modules.

protoc's Python output imports a sibling .proto's module by its proto path
(`from mugl.v1 import motion_pb2 as ...`); inside the package the modules
live in mugl_client/_proto/, so those imports become relative
(`from . import motion_pb2 as ...`). Fails, rather than shipping a stub that
cannot be imported, if an import of the proto package is left over.

    fix_stub_imports.py GENERATED_DIR OUTPUT_DIR NAME...
"""
import pathlib
import re
import sys

_ABSOLUTE = re.compile(r"^from mugl\.v1 import ", re.MULTILINE)
_LEFT_OVER = re.compile(r"^\s*(from|import)\s+mugl(\.|\s)", re.MULTILINE)


def main(argv):
    if len(argv) < 4:
        print(__doc__, file=sys.stderr)
        return 2
    source, target = pathlib.Path(argv[1]), pathlib.Path(argv[2])
    target.mkdir(parents=True, exist_ok=True)
    for name in argv[3:]:
        text = (source / "mugl" / "v1" / name).read_text(encoding="utf-8")
        text = _ABSOLUTE.sub("from . import ", text)
        if _LEFT_OVER.search(text):
            print(f"fix_stub_imports: {name} still imports the mugl package "
                  "by its proto path", file=sys.stderr)
            return 1
        out = target / name
        tmp = out.with_suffix(".py.tmp")
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
