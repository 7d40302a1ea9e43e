#!/usr/bin/python3
"""Checks that a paper report (scripts/paper_demo.sh's DIR) shows both tyres: the paper's
claims with the linear tyre and beside each the same claim on the unilateral tyre, and a
road-holding table per figure (Figs. 4-9) with a row of each tyre for every run of it.

  check_paper_report.py DIR      exit 0 when all is there, 1 naming what is missing
"""
import json
import os
import re
import sys


def fail(msg):
    sys.exit(f"check_paper_report: {msg}")


def section(text, heading):
    """The lines under a markdown heading, up to the next heading of the same or a higher level."""
    level = len(heading) - len(heading.lstrip("#"))
    lines = text.split("\n")
    try:
        start = lines.index(heading)
    except ValueError:
        fail(f"report.md has no `{heading}`")
    out = []
    for line in lines[start + 1:]:
        m = re.match(r"^(#+) ", line)
        if m and len(m.group(1)) <= level:
            break
        out.append(line)
    return out


def main(out):
    with open(os.path.join(out, "report.md")) as f:
        report = f.read()
    with open(os.path.join(out, "claims.json")) as f:
        claims = json.load(f)
    path = os.path.join(out, "claims-unilateral.json")
    if not os.path.exists(path):
        fail(f"{path}: missing (the report was made without the unilateral runs)")
    with open(path) as f:
        uclaims = json.load(f)
    if len(uclaims) != len(claims):
        fail(f"{len(uclaims)} unilateral claims for {len(claims)} linear ones")
    # The both-tyres table: one row per claim, the linear and the unilateral figure each a number.
    rows = [l for l in section(report, "## Both tyres: the paper's claims on a tyre that leaves the road")
            if l.startswith("| ") and not l.startswith("| figure")]
    if len(rows) != len(claims):
        fail(f"the both-tyres table has {len(rows)} rows for {len(claims)} claims")
    for row, c, u in zip(rows, claims, uclaims):
        cells = [x.strip() for x in row.strip("|").split("|")]
        if len(cells) != 10 or cells[0] != c["figure"] or cells[0] != u["figure"]:
            fail(f"both-tyres row for {c['figure']} is malformed: {row}")
        for k in (3, 6):
            try:
                float(cells[k])
            except ValueError:
                fail(f"both-tyres row {row}: `{cells[k]}` is not a measured figure")
        for k in (5, 8):
            if cells[k] not in ("holds", "**does not hold**", "not reproduced"):
                fail(f"both-tyres row {row}: `{cells[k]}` is not a verdict")
    # Road holding per figure: a linear and a unilateral row per run, three quadruples each.
    for n in range(4, 10):
        heading = next((l for l in report.split("\n") if l.startswith(f"### Road holding, Fig. {n}:")), None)
        if heading is None:
            fail(f"report.md has no road-holding table for Fig. {n}")
        body = [l for l in section(report, heading) if l.startswith("| ") and not l.startswith("| run")]
        tyres = {}
        for l in body:
            cells = [x.strip() for x in l.strip("|").split("|")]
            if len(cells) != 5 or any(len(c.split(" / ")) != 4 for c in cells[2:]):
                fail(f"Fig. {n} road-holding row is malformed: {l}")
            tyres.setdefault(cells[0], set()).add(cells[1])
        if not tyres or any(t != {"linear", "unilateral"} for t in tyres.values()):
            fail(f"Fig. {n} road holding: runs and their tyres {tyres}, expected each run with both")
    # The passive car on the paper's road leaves it on the unilateral tyre, and suspd says so.
    with open(os.path.join(out, "road-holding.json")) as f:
        holding = json.load(f)
    passive = next((h for h in holding if h["run"] == "passive" and h["tyre"] == "unilateral"), None)
    if passive is None or not passive["off_road_kind"] == "airborne" or not max(passive["off_road_percent"]) > 0:
        fail(f"the passive car on the unilateral tyre has no wheel in the air: {passive}")
    print(f"check_paper_report: {out}: both tyres, {len(claims)} claims each, road holding for Figs. 4-9")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: check_paper_report.py DIR")
    main(sys.argv[1])
