#!/usr/bin/env python3
"""Every relative link of the README, the changelog and the manual (docs/*.md) names a file
that exists, every #anchor into a Markdown file names one of its headings, and every page of
docs/ is in the site's navigation (mkdocs.yml). Prints each
broken link as FILE: TARGET and exits 1 when there is one."""
import glob
import os
import re
import sys

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def anchors(path):
    # GitHub's rule: lower case, punctuation dropped, spaces to hyphens.
    out = set()
    for line in open(path, encoding="utf-8"):
        m = re.match(r"#+\s+(.*)", line)
        if m:
            a = re.sub(r"[^\w\- ]", "", m.group(1).strip().lower()).replace(" ", "-")
            out.add(a)
    return out


files = ["README.md", "CHANGELOG.md"] + sorted(glob.glob("docs/*.md", root_dir=root))
broken = 0
for rel in files:
    path = os.path.join(root, rel)
    text = open(path, encoding="utf-8").read()
    text = re.sub(r"```.*?```", "", text, flags=re.S)  # links inside code blocks are code
    for m in re.finditer(r"\]\(([^)\s]+)\)", text):
        target = m.group(1)
        if re.match(r"[a-z]+:", target):
            continue  # http:, https:, mailto: — not this tree's to check
        file_part, _, anchor = target.partition("#")
        dest = os.path.normpath(os.path.join(os.path.dirname(path), file_part)) if file_part else path
        if not os.path.exists(dest):
            print(f"{rel}: {target}: no such file")
            broken += 1
        elif anchor and dest.endswith(".md") and anchor not in anchors(dest):
            print(f"{rel}: {target}: no heading #{anchor} in {os.path.relpath(dest, root)}")
            broken += 1
# Every page of the manual is in the site's navigation (mkdocs.yml), so none is unreachable.
nav = open(os.path.join(root, "mkdocs.yml"), encoding="utf-8").read()
for rel in sorted(glob.glob("docs/**/*.md", root_dir=root, recursive=True)):
    page = os.path.relpath(rel, "docs")
    if not re.search(r":\s*" + re.escape(page) + r"\s*$", nav, flags=re.M):
        print(f"{rel}: not in mkdocs.yml's nav")
        broken += 1
print(f"links: {len(files)} files checked, {broken} broken")
sys.exit(1 if broken else 0)
