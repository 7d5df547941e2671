#!/usr/bin/python3
"""Paste a demo run's tables into docs/study.md and docs/condition.md, between their markers.

Usage: tools/dev/paste_tables.py RESULTS  (RESULTS: OUT/demo/results of `make -C data demo
alignment condition map`). tests/programs/demo.sh checks that those tables are a run's; this
writes them, so that a rerun is pasted by a program, never by hand.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
PASTES = [  # (file, marker, result file)
    ("docs/study.md", "study table", "summary.md"),
    ("docs/study.md", "alignment table", "alignment.md"),
    ("docs/condition.md", "condition full", "condition.md"),
    ("docs/condition.md", "roughness aba table", "roughness_aba.md"),
    ("docs/condition.md", "indices table", "indices.md"),
    ("docs/trust.md", "trust table", "trust.md"),
    ("docs/map.md", "map table", "map.md"),
]


def paste(text, marker, table):
    pattern = re.compile(rf"(<!-- {re.escape(marker)} -->\n)(.*?)(<!-- end -->)", re.S)
    if not pattern.search(text):
        sys.exit(f"paste_tables.py: no '<!-- {marker} -->' ... '<!-- end -->' block")
    return pattern.sub(lambda m: m.group(1) + table.rstrip("\n") + "\n" + m.group(3), text, count=1)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__.strip().splitlines()[2])
    results = pathlib.Path(sys.argv[1])
    for name, marker, result in PASTES:
        path = ROOT / name
        table = (results / result).read_text()
        path.write_text(paste(path.read_text(), marker, table))
        print(f"{name}: {marker} <- {results / result}")


if __name__ == "__main__":
    main()
