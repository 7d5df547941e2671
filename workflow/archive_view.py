#!/usr/bin/python3
"""One view of an archive: every journey's quality indicators in one CSV and one figure.

Run in the working directory of workflow/Snakefile, after its steps (docs/workflow.md):

    archive_view.py journey --manifest archive.csv --methods "dint qcar cnn_nophys cnn" \
        --journey J -o view/journeys/J.json                  (once per journey)
    archive_view.py archive --manifest archive.csv --methods "dint qcar cnn_nophys cnn" \
        --rows view/journeys --csv view/archive.csv --figure view/archive.png

Per journey (a row "journey") and per surveyed segment (a row "segment": the journeys that share
a reference) the CSV holds: the alignment's confidence and correction (shift_m, from the
rtw-align --report JSON), per method the estimate's RMS (rtw-info), its RMSE against the aligned
reference and against the truth where they exist (rtw-compare), and for the CNNs the RMS of the
trust channels trust_decoder and trust_physics (rtw-info of rtw-cnn --both's output) and the RMSE
of the reconstructed ABA (rtw-compare). A segment's RMS and RMSE values pool its journeys'
samples (sqrt(sum n_i x_i^2 / sum n_i)); its confidence is the lowest, its correction the largest
in magnitude. Profiles are in mm, ABA in m/s^2. The figure (rtw-plot) shows the journeys in the
CSV's order, the value of column `figure_x` on its x axis.

This file also holds the manifest reader the Snakefile uses, so that the two agree on names.
"""
import argparse
import csv
import json
import math
import os
import re
import subprocess
import sys
import tempfile

COLUMNS = ("path", "vehicle", "axle", "date", "direction", "reference", "split")
SPLITS = ("train", "val", "test")
NAME = r"[A-Za-z0-9][A-Za-z0-9_.-]*"
MAGIC = b"RTW1\n"
MAX_HEADER = 64 * 1024
REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


class ManifestError(Exception):
    pass


def _show(value):
    """A manifest's value in a message: control characters escaped, so the message stays one
    harmless line (as the programs' cli::printable)."""
    return "".join(c if 32 <= ord(c) != 127 else repr(c)[1:-1] for c in value)


def _archive_path(p, manifest_dir):
    """Relative manifest paths are relative to the manifest's folder; they stay relative (to the
    working directory), so that commands and the history lines of the outputs do not depend on
    where the archive and the working directory are mounted."""
    if not p or os.path.isabs(p):
        return p
    return os.path.relpath(os.path.join(manifest_dir, p))


def read_manifest(path):
    """The recordings of a manifest, {journey: row}, in the manifest's order. A journey is named
    by the column journey or else by the file name without .rtw; its segment by the column
    segment or else by the reference's file name without .rtw."""
    try:
        # utf-8-sig: a spreadsheet's byte-order mark is not part of the first column's name.
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.DictReader(f)
            rows, fields = list(reader), reader.fieldnames or []
    except OSError as e:
        raise ManifestError(f"{path}: {e.strerror}")
    except (UnicodeDecodeError, csv.Error) as e:
        raise ManifestError(f"{path}: not a UTF-8 CSV file ({e})")
    missing = [c for c in COLUMNS if c not in fields]
    if missing:
        raise ManifestError(f"{path}: no column {', '.join(missing)} (columns: {', '.join(COLUMNS)})")
    mdir = os.path.dirname(os.path.abspath(path))
    journeys, lines = {}, {}
    for n, r in enumerate(rows, 2):
        r = {k: (v or "").strip() for k, v in r.items() if k is not None}
        if not r["path"]:
            raise ManifestError(f"{path}:{n}: empty path")
        j = r.get("journey") or re.sub(r"\.rtw$", "", os.path.basename(r["path"]))
        if not re.fullmatch(NAME, j):
            raise ManifestError(f"{path}:{n}: journey name '{_show(j)}' is not letters, digits, '_', '.', '-'")
        if j in journeys:
            raise ManifestError(f"{path}:{n}: journey '{_show(j)}' twice (a journey column names them)")
        if not re.fullmatch(NAME, r["vehicle"]):
            raise ManifestError(f"{path}:{n}: vehicle '{_show(r['vehicle'])}' is not letters, digits, '_', '.', '-'")
        if r["split"] not in SPLITS:
            raise ManifestError(f"{path}:{n}: split '{_show(r['split'])}' is not one of {', '.join(SPLITS)}")
        if bool(r.get("truth")) != bool(r.get("truth_profile")):
            raise ManifestError(f"{path}:{n}: truth and truth_profile go together")
        r["journey"] = j
        for k in ("path", "reference", "truth", "truth_profile"):
            r[k] = _archive_path(r.get(k, ""), mdir)
        r["segment"] = r.get("segment") or (
            re.sub(r"\.rtw$", "", os.path.basename(r["reference"])) if r["reference"] else "")
        journeys[j] = r
        lines[j] = n
    if not journeys:
        raise ManifestError(f"{path}: no recordings")
    # The files last, so that a manifest's syntax is judged whole before any file is opened.
    for j, r in journeys.items():
        _check_stream(path, lines[j], "path", r["path"], "time")
        if r["reference"]:
            _check_stream(path, lines[j], "reference", r["reference"], "space")
    return journeys


def _stream_domain(file):
    """The `domain` of an RTW stream's header (rtw-stream(5)), or None when the file is not one.
    Reads the header only: a recording may be gigabytes."""
    with open(file, "rb") as f:
        head = f.read(MAX_HEADER)
    if not head.startswith(MAGIC):
        return None
    end = head.find(b"\n\n", len(MAGIC) - 1)
    if end < 0:
        return None
    for line in head[len(MAGIC):end].decode("utf-8", "replace").split("\n"):
        key, _, value = line.partition(":")
        if key == "domain":
            return value.strip(" \t")
    return None


def _check_stream(manifest, n, column, file, domain):
    """A manifest's file must exist and be an RTW stream in the domain its column needs (a
    recording in time, a trolley reference in space), so that no job starts on a wrong file."""
    if any(ord(c) < 32 or ord(c) == 127 for c in file):
        raise ManifestError(f"{manifest}:{n}: {column} '{_show(file)}' has a control character")
    try:
        got = _stream_domain(file)
    except OSError as e:
        raise ManifestError(f"{manifest}:{n}: {column} '{_show(file)}': {e.strerror}")
    if got is None:
        raise ManifestError(f"{manifest}:{n}: {column} '{_show(file)}' is not an RTW stream")
    if got != domain:
        raise ManifestError(
            f"{manifest}:{n}: {column} '{_show(file)}' is in the {_show(got)} domain, not in {domain}")


def _load(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def _channel(info, name):
    for c in info["channels"]:
        if c["name"] == name:
            return c
    raise SystemExit(f"archive_view: error: {info['source']}: no channel '{name}'")


def journey_row(r, methods):
    j = r["journey"]
    row = {k: r.get(k, "") for k in ("journey", "vehicle", "axle", "date", "direction", "split", "segment")}
    row["row"] = "journey"
    report = _load(f"aligned/{j}.json") if r["reference"] else None
    if report is not None:
        row["align_confidence"] = (report["confidence"], 1)
        row["align_shift_m"] = (report["shift_m"], 1)
        row["align_low_confidence"] = "yes" if report.get("low_confidence") else "no"
    for m in methods:
        info = _load(f"info/{m}/{j}.json")
        if info is None:
            continue
        est = _channel(info, "profile")  # every method appends its estimate as profile
        row[f"{m}_rms_mm"] = (1e3 * est["rms"], est["count"])
        for kind in ("ref", "truth"):
            s = _load(f"cmp/{m}/{j}.{kind}.json")
            if s is not None:
                row[f"{m}_{kind}_rmse_mm"] = (1e3 * s[0]["rmse"], s[0]["count"])
        if m.startswith("cnn"):
            for t in ("decoder", "physics"):
                c = _channel(info, f"trust_{t}")
                row[f"{m}_trust_{t}_rms"] = (c["rms"], c["count"])
                s = _load(f"cmp/{m}/{j}.{t}.json")
                if s is not None:
                    row[f"{m}_{t}_rmse"] = (s[0]["rmse"], s[0]["count"])
    return row


def segment_row(segment, rows, columns):
    out = {"row": "segment", "segment": segment, "journey": str(len(rows))}
    for k in ("vehicle", "direction", "split"):
        values = sorted({r[k] for r in rows})
        out[k] = values[0] if len(values) == 1 else "mixed"
    for c in columns:
        vals = [r[c] for r in rows if isinstance(r.get(c), tuple)]
        if not vals:
            continue
        if c == "align_confidence":
            out[c] = (min(v for v, _ in vals), 1)
        elif c == "align_shift_m":
            out[c] = (max((v for v, _ in vals), key=abs), 1)
        else:
            n = sum(w for _, w in vals)
            out[c] = (math.sqrt(sum(w * v * v for v, w in vals) / n) if n else float("nan"), n)
    low = [r.get("align_low_confidence") for r in rows]
    out["align_low_confidence"] = "yes" if "yes" in low else ("no" if "no" in low else "")
    return out


def value_columns(methods):
    cols = ["align_confidence", "align_shift_m"]
    for m in methods:
        cols += [f"{m}_rms_mm", f"{m}_ref_rmse_mm", f"{m}_truth_rmse_mm"]
        if m.startswith("cnn"):
            cols += [f"{m}_trust_decoder_rms", f"{m}_trust_physics_rms", f"{m}_decoder_rmse", f"{m}_physics_rmse"]
    return cols


def write_csv(path, rows, methods):
    cols = ["row", "figure_x", "journey", "segment", "vehicle", "axle", "date", "direction", "split",
            "align_low_confidence"] + value_columns(methods)
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow([f"{r[c][0]:.6g}" if isinstance(r.get(c), tuple) else r.get(c, "") for c in cols])
    os.replace(tmp, path)


def write_figure(path, rows, methods):
    """Panels of rtw-plot over the journeys (x: figure_x). A series is drawn over the leading
    journeys that have it; journeys without a reference come last, so a gap never splits one."""
    panels = [[("align_confidence", "alignment confidence", "1")],
              [("align_shift_m", "alignment correction (shift)", "m")],
              [(f"{m}_ref_rmse_mm", f"{m} RMSE vs reference", "m") for m in methods],
              [(f"{m}_rms_mm", f"{m} RMS of the estimate", "m") for m in methods],
              [(f"{m}_trust_{t}_rms", f"{m} trust_{t} RMS", "m/s^2")
               for m in methods if m == "cnn" for t in ("decoder", "physics")]]
    sys.path.insert(0, os.path.join(REPO, "python"))
    import rtwstream  # NumPy: only the figure needs it

    steps = max(4, -(-2800 // len(rows)))  # samples per journey: two per pixel column or more

    with tempfile.TemporaryDirectory() as tmp:
        args = []
        for panel in panels:
            series = []
            for col, label, unit in panel:
                vals = []
                for r in rows:
                    if not isinstance(r.get(col), tuple):
                        break
                    vals.append(r[col][0] / (1e3 if col.endswith("_mm") else 1))
                if not vals:
                    continue
                f = os.path.join(tmp, f"{col}.rtw")
                # A step per journey, [x - 0.5, x + 0.5): rtw-plot draws samples, not markers.
                h = rtwstream.make_header(1, "time", steps, start=0.5, channel_names=[col], units=[unit])
                rtwstream.write(f, h, [[v] for v in vals for _ in range(steps)])
                series.append(f"{f}:0:{label}")
            if series:
                args += (["--panel"] if args else []) + series
        title = f"{len(rows)} journeys: quality indicators"
        command = ["rtw-plot", "-o", path, "--title", title, "--panel-height", "220",
                   "--x-label", "journey (figure_x of archive.csv)",
                   "--range", "0.5", f"{len(rows) + 0.5}"]
        subprocess.run(command + args, check=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    one = sub.add_parser("journey", help="one journey's row, as JSON")
    one.add_argument("--journey", required=True)
    one.add_argument("-o", "--output", required=True)
    every = sub.add_parser("archive", help="every journey's row and each segment's, CSV and figure")
    every.add_argument("--rows", required=True, help="the folder of the journeys' rows (JOURNEY.json)")
    every.add_argument("--csv", required=True)
    every.add_argument("--figure", required=True)
    for p in (one, every):
        p.add_argument("--manifest", required=True)
        p.add_argument("--methods", required=True)
    a = ap.parse_args()
    try:
        journeys = read_manifest(a.manifest)
    except ManifestError as e:
        sys.exit(f"archive_view: error: {e}")
    methods = a.methods.split()
    if a.command == "journey":
        if a.journey not in journeys:
            sys.exit(f"archive_view: error: {a.manifest}: no journey '{a.journey}'")
        row = journey_row(journeys[a.journey], methods)
        tmp = a.output + ".tmp"
        with open(tmp, "w") as f:
            json.dump(row, f, indent=0, sort_keys=True)
        os.replace(tmp, a.output)
        return
    rows = []
    for j in journeys:
        with open(os.path.join(a.rows, f"{j}.json")) as f:
            rows.append({k: tuple(v) if isinstance(v, list) else v for k, v in json.load(f).items()})
    # Journeys grouped by segment (in the order segments first appear), those without a
    # reference last; each segment's pooled row after its journeys.
    segments = list(dict.fromkeys(r["segment"] for r in rows if r["segment"]))
    ordered = [r for s in segments for r in rows if r["segment"] == s] + [r for r in rows if not r["segment"]]
    for i, r in enumerate(ordered, 1):
        r["figure_x"] = str(i)
    cols = value_columns(methods)
    table = ordered + [segment_row(s, [r for r in rows if r["segment"] == s], cols) for s in segments]
    write_csv(a.csv, table, methods)
    write_figure(a.figure, ordered, methods)


if __name__ == "__main__":
    main()
