#!/usr/bin/python3
"""Compares a MAT 7.3 recording with a CSV recording, value by value, through h5py: a reader
that shares no code with the recorder (libmatio writes the file, HDF5's own library reads it).

  mat_vs_csv.py FILE.csv FILE.mat [--comments TEXT ...] [--meta KEY=VALUE ...]

Every CSV column must equal the MAT file's: numbers exactly (the CSV's shortest round-trip text
parses back to the same double), the text columns as their codes' legend entries. The MAT
file's meta.comments must be the CSV's "# ..." lines, or --comments when given (a server's
CSV has none; susp record's MAT file says "gaps: none"); --meta checks text fields of meta.
Exit 0 when they agree, 1 with the first differences otherwise, 2 on bad usage.
"""
import argparse
import csv
import math
import sys

import h5py
import numpy as np

CORNERS = ["fr", "fl", "rr", "rl"]


def text_of(f, dataset):
    """A MATLAB char array (uint16 codes) as a str; '' for an empty one."""
    if dataset.attrs.get("MATLAB_empty", 0):
        return ""
    return "".join(chr(c) for c in np.asarray(dataset[()]).flatten(order="F"))


def cellstr_of(f, dataset):
    """A MATLAB cellstr as a list of str, in MATLAB's (column-major) order."""
    if dataset.attrs.get("MATLAB_empty", 0):
        return []
    refs = np.asarray(dataset[()]).flatten(order="F")
    return [text_of(f, f[r]) for r in refs]


def rows_of(f, name):
    """A MATLAB N x C array as numpy (N, C): HDF5 holds MATLAB's arrays transposed."""
    d = f[name]
    if d.attrs.get("MATLAB_empty", 0):
        return np.zeros((0, 1))
    return np.asarray(d[()]).T


def same(a, b):
    return a == b or (math.isnan(a) and math.isnan(b))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv")
    ap.add_argument("mat")
    ap.add_argument("--comments", nargs="*", default=None)
    ap.add_argument("--meta", nargs="*", default=[])
    args = ap.parse_args()

    comments, lines, units = [], [], None
    with open(args.csv, newline="") as fh:
        for line in fh:
            if line.startswith("# units: ") and units is None:
                units = line[len("# units: "):].rstrip("\n").split(",")  # the header's units
            elif line.startswith("# "):
                comments.append(line[2:].rstrip("\n"))
            else:
                lines.append(line)
    table = list(csv.reader(lines))
    header, body = table[0], table[1:]

    f = h5py.File(args.mat, "r")
    legends = {
        n: cellstr_of(f, f[n + "_legend"]) for n in ["mode", "faults", "ftc", "saturated", "fdi"]
    }
    residuals = cellstr_of(f, f["residual_names"])
    if cellstr_of(f, f["corners"]) != CORNERS:
        print("corners:", cellstr_of(f, f["corners"]), "expected", CORNERS)
        return 1
    # Each CSV column: where it is in the MAT file (variable, column) and how to compare.
    where = {"step": ("step", 0), "t": ("t", 0)}
    for i in range(22):
        where[f"x{i + 1}"] = ("x", i)
        where[f"y{i + 1}"] = ("y", i)
    for name in ["zdd", "thetadd", "phidd", "zhat", "zdhat", "mode", "faults", "ftc", "saturated",
                 "fdi", "airborne"]:
        where[name] = (name, 0)
    for j, r in enumerate(residuals):
        where[f"r_{r}"] = ("residual", j)
    for prefix in ["f", "fd", "u", "zr"]:
        for j, c in enumerate(CORNERS):
            where[f"{prefix}_{c}"] = (prefix, j)
    # Every column named with its unit, the CSV's.
    if cellstr_of(f, f["columns"]) != header:
        print("columns:", cellstr_of(f, f["columns"]), "expected the CSV's header", header)
        return 1
    if units is None or cellstr_of(f, f["units"]) != units or len(units) != len(header):
        print("units:", cellstr_of(f, f["units"]), "expected the CSV's", units)
        return 1
    missing = [h for h in header if h not in where]
    if missing:
        print("CSV columns this reader does not know:", missing)
        return 1
    arrays = {name: rows_of(f, name) for name in {v for v, _ in where.values()}}

    problems = []
    for name, a in arrays.items():
        if a.shape[0] != len(body):
            problems.append(f"{name}: {a.shape[0]} rows, the CSV {len(body)}")
    if problems:
        print("\n".join(problems))
        return 1
    compared = 0
    for k, row in enumerate(body):
        for col, text in zip(header, row):
            var, j = where[col]
            value = arrays[var][k, j]
            if var == "step":
                ok = int(value) == int(text)
            elif var in legends:
                ok = 1 <= value <= len(legends[var]) and legends[var][int(value) - 1] == text
                value = legends[var][int(value) - 1] if 1 <= value <= len(legends[var]) else value
            else:
                ok = same(float(value), float(text))
            compared += 1
            if not ok and len(problems) < 10:
                problems.append(f"row {k} (step {row[0]}) {col}: MAT {value!r}, CSV {text!r}")
            elif not ok:
                problems.append(None)
    meta = f["meta"]
    expected_comments = comments if args.comments is None else args.comments
    got = cellstr_of(f, meta["comments"])
    if got != expected_comments:
        problems.append(f"meta.comments: {got!r}, expected {expected_comments!r}")
    gaps = [c for c in expected_comments if c.startswith("gap:")]
    if cellstr_of(f, meta["gaps"]) != gaps:
        problems.append(f"meta.gaps: {cellstr_of(f, meta['gaps'])!r}, expected {gaps!r}")
    if int(np.asarray(meta["rows"][()]).item()) != len(body):
        problems.append(f"meta.rows: {meta['rows'][()]}, expected {len(body)}")
    for kv in args.meta:
        key, _, value = kv.partition("=")
        if text_of(f, meta[key]) != value:
            problems.append(f"meta.{key}: {text_of(f, meta[key])!r}, expected {value!r}")
    if problems:
        shown = [p for p in problems if p is not None]
        print("\n".join(shown))
        print(f"{len(problems)} difference(s) in {compared} values")
        return 1
    print(f"{len(body)} rows, {len(header)} columns, {compared} values equal; "
          f"comments {got!r}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
