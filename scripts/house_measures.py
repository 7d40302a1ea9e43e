#!/usr/bin/env python3
"""Size measures of the production C++ code: files over 600 lines, functions over 120 lines.

Production code is every C/C++ source under common/src, common/include, server and client
(tests live under tests/ and are not measured). A file's length is its number of lines (as
`wc -l` counts them). A function's length runs from the first line of its signature to the
line of its closing brace, inclusive, blank lines and comments included: that is what a reader
scrolls through. Lambdas and local classes count as part of the function that holds them.

Functions are found by a brace-matching scanner (stdlib only, no compiler needed): comments,
string, raw-string and character literals and preprocessor lines are blanked first, so that a
brace inside them cannot mislead it; then each `{` at namespace or class scope is classified
from the text before it (namespace, class, initializer, or a function body when that text ends
in a parameter list, possibly with qualifiers, a trailing return type or a constructor's
member initializers).

Usage: scripts/house_measures.py [--report] [--root DIR] [--max-file N] [--max-function N]
Exit codes: 0 when nothing exceeds (or with --report), 1 when something exceeds, 2 on bad use.
"""
import argparse
import os
import re
import sys

PRODUCTION_DIRS = ("common/src", "common/include", "server", "client")
EXTENSIONS = (".cpp", ".hpp", ".h", ".cc", ".c")
IDENT = re.compile(r"[A-Za-z_][A-Za-z_0-9]*")
# Tokens that may follow a function's parameter list before its body.
TRAILING = ("const", "override", "final", "noexcept", "volatile", "mutable", "&", "&&", "try")


def blank(text):
    """Returns text with comments, literals and preprocessor lines replaced by spaces.

    Newlines are kept, so line numbers stay right; a literal keeps its quotes so that
    `extern "C"` still reads as a word followed by a literal.
    """
    out = []
    i, n = 0, len(text)
    at_line_start = True
    while i < n:
        c = text[i]
        if c == "\n":
            out.append(c)
            i += 1
            at_line_start = True
            continue
        if at_line_start and c in " \t":
            out.append(c)
            i += 1
            continue
        if at_line_start and c == "#":
            # A preprocessor line, with its backslash continuations.
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append(" \n")
                    i += 2
                    continue
                out.append(" ")
                i += 1
            continue
        at_line_start = False
        if text.startswith("//", i):
            while i < n and text[i] != "\n":
                out.append(" ")
                i += 1
            continue
        if text.startswith("/*", i):
            end = text.find("*/", i + 2)
            end = n if end < 0 else end + 2
            out.append(re.sub(r"[^\n]", " ", text[i:end]))
            i = end
            continue
        raw = re.match(r'(?:u8|u|U|L)?R"([^()\\ \n]{0,16})\(', text[i:i + 24])
        if raw and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            closing = ")" + raw.group(1) + '"'
            end = text.find(closing, i + raw.end())
            end = n if end < 0 else end + len(closing)
            body = re.sub(r"[^\n]", " ", text[i + 1:end - 1])
            out.append('"' + body + '"')
            i = end
            continue
        if c in "\"'":
            # A digit separator (1'000) is not a character literal.
            if c == "'" and i > 0 and text[i - 1].isalnum() and i + 1 < n and text[i + 1].isalnum():
                prev = re.search(r"[A-Za-z_0-9.]*$", text[:i]).group(0)
                if prev[:1].isdigit():
                    out.append(" ")
                    i += 1
                    continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j, n - 1)
            out.append(c + " " * (j - i - 1) + c)
            i = j + 1
            continue
        out.append(c)
        i += 1
    return "".join(out)


def match_open(s, close_index, open_ch, close_ch):
    """Index of the bracket opening the one at close_index in s, or -1."""
    depth = 0
    for k in range(close_index, -1, -1):
        if s[k] == close_ch:
            depth += 1
        elif s[k] == open_ch:
            depth -= 1
            if depth == 0:
                return k
    return -1


def strip_trailing(head):
    """Removes qualifiers and a trailing return type after a parameter list."""
    while True:
        h = head.rstrip()
        arrow = _depth0_arrow(h)
        if arrow >= 0:
            h = h[:arrow].rstrip()
        for word in TRAILING:
            if h.endswith(word) and (not word[0].isalpha() or not _ident_char(h, len(h) - len(word) - 1)):
                h = h[: len(h) - len(word)]
                break
        else:
            if h.endswith(")"):
                # noexcept(...) is a qualifier, not the parameter list.
                start = match_open(h, len(h) - 1, "(", ")")
                before = h[:start].rstrip() if start >= 0 else ""
                if before.endswith("noexcept") and not _ident_char(before, len(before) - 9):
                    h = before[:-8]
                    continue
            return h
        head = h


def _ident_char(s, k):
    return 0 <= k < len(s) and (s[k].isalnum() or s[k] == "_")


def _depth0_arrow(h):
    """Index of a `->` outside brackets that follows the last `)` (a trailing return type)."""
    depth = 0
    last_close = -1
    for k, ch in enumerate(h):
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
            if depth == 0:
                last_close = k
    k = h.find("->", max(last_close, 0))
    while k >= 0:
        if _depth_at(h, k) == 0 and last_close >= 0 and k > last_close:
            return k
        k = h.find("->", k + 2)
    return -1


def _depth_at(s, index):
    depth = 0
    for ch in s[:index]:
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
    return depth


def ctor_colon(head):
    """Index of a constructor's member-initializer colon in head, or -1."""
    depth = 0
    k = 0
    while k < len(head):
        ch = head[k]
        if ch in "([{<":
            depth += 1 if ch != "<" or _is_template_angle(head, k) else 0
        elif ch in ")]}":
            depth -= 1
        elif ch == ">" and depth > 0 and _is_template_close(head, k):
            depth -= 1
        elif ch == ":" and depth == 0:
            if head.startswith("::", k):
                k += 2
                continue
            if strip_trailing(head[:k]).endswith(")"):
                return k
        k += 1
    return -1


def _is_template_angle(s, k):
    return k > 0 and (_ident_char(s, k - 1) or s[k - 1] == " ") and not s.startswith("<<", k) and not s[k - 1] == "<"


def _is_template_close(s, k):
    return not s.startswith(">>=", k) and not (k > 0 and s[k - 1] == "-")


def function_name(decl):
    """The (qualified) name before the parameter list that ends decl, or '?'."""
    start = match_open(decl, len(decl) - 1, "(", ")")
    if start < 0:
        return "?"
    before = decl[:start].rstrip()
    m = re.search(r"((?:[A-Za-z_][A-Za-z_0-9]*(?:<[^<>;{}]*>)?\s*::\s*)*~?(?:operator\s*[^\sA-Za-z_0-9(][^\s(]*|operator\s+[A-Za-z_][\w:<>\s*&]*|operator\s*\(\s*\)|[A-Za-z_][A-Za-z_0-9]*))$", before)
    return re.sub(r"\s+", "", m.group(1)) if m else "?"


def classify(head):
    """'container', 'function' (with its name) or 'data' for the text before a `{`."""
    h = re.sub(r"\b(public|private|protected)\s*:(?!:)", " ", head).strip()
    h = re.sub(r"^(\s*template\s*<[^{};]*?>\s*)+", "", h) if h.startswith("template") else h
    words = IDENT.findall(h)
    if not h or (words and words[0] in ("namespace", "extern") and "(" not in h):
        return "container", None
    if words and words[0] in ("class", "struct", "union") and "(" not in h.split(":")[0]:
        return "container", None
    if words and words[0] == "enum":
        return "data", None
    colon = ctor_colon(h)
    decl = h[:colon].rstrip() if colon >= 0 else h
    decl = strip_trailing(decl).rstrip()
    if colon >= 0:
        # The body follows a member initializer's `)` or `}`; an identifier before the brace
        # means this brace is itself a member initializer.
        if h.rstrip()[-1:] not in (")", "}"):
            return "member-init", None
    if not decl.endswith(")"):
        return "data", None
    # `T x = f(...) {` cannot be; `= ... (` heads are initializers unless they are lambdas.
    start = match_open(decl, len(decl) - 1, "(", ")")
    prefix = decl[:start]
    if re.search(r"(?<![=!<>])=(?!=)", prefix) and not prefix.rstrip().endswith("]"):
        return "data", None
    if prefix.rstrip().endswith("]"):
        return "function", "lambda"
    if re.search(r"\b(if|for|while|switch|return|catch)\s*$", prefix):
        return "data", None
    return "function", function_name(decl)


def scan_functions(text):
    """Yields (name, first_line, last_line) for each function defined in text (1-based)."""
    s = blank(text)
    line_of = []
    line = 1
    for ch in s:
        line_of.append(line)
        if ch == "\n":
            line += 1
    results = []
    head_start = 0
    pending_init = None  # head start kept across member-initializer braces
    k = 0
    n = len(s)
    # Scope stack of container braces only; function and data bodies are skipped whole.
    while k < n:
        ch = s[k]
        if ch in ";}":
            head_start = k + 1
            pending_init = None
            k += 1
            continue
        if ch != "{":
            k += 1
            continue
        start = pending_init if pending_init is not None else head_start
        head = s[start:k]
        kind, name = classify(head)
        if kind == "container":
            head_start = k + 1
            pending_init = None
            k += 1
            continue
        end = _matching_brace(s, k)
        if kind == "member-init":
            pending_init = start
            k = end + 1
            continue
        if kind == "function":
            first = start + (len(head) - len(head.lstrip()))
            results.append((name, line_of[first], line_of[min(end, n - 1)]))
        head_start = end + 1
        pending_init = None
        k = end + 1
    return results


def _matching_brace(s, k):
    depth = 0
    for j in range(k, len(s)):
        if s[j] == "{":
            depth += 1
        elif s[j] == "}":
            depth -= 1
            if depth == 0:
                return j
    return len(s) - 1


def production_files(root):
    files = []
    for top in PRODUCTION_DIRS:
        for dirpath, dirnames, filenames in os.walk(os.path.join(root, top)):
            dirnames[:] = sorted(d for d in dirnames if d not in ("tests", "test", "vendor"))
            for f in sorted(filenames):
                if f.endswith(EXTENSIONS):
                    files.append(os.path.join(dirpath, f))
    return files


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--report", action="store_true", help="print only; always exit 0")
    p.add_argument("--root", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    p.add_argument("--max-file", type=int, default=600, metavar="LINES")
    p.add_argument("--max-function", type=int, default=120, metavar="LINES")
    p.add_argument("--list", metavar="FILE", help="print every function of FILE with its length")
    args = p.parse_args(argv)
    root = os.path.abspath(args.root)

    if args.list:
        with open(args.list, encoding="utf-8", errors="replace") as f:
            for name, a, b in scan_functions(f.read()):
                print(f"{b - a + 1:5d}  {args.list}:{a}  {name}")
        return 0

    long_files, long_functions = [], []
    n_files = n_functions = 0
    for path in production_files(root):
        with open(path, encoding="utf-8", errors="replace") as f:
            text = f.read()
        rel = os.path.relpath(path, root)
        n_files += 1
        lines = text.count("\n") + (0 if text.endswith("\n") or not text else 1)
        if lines > args.max_file:
            long_files.append((lines, rel))
        for name, a, b in scan_functions(text):
            n_functions += 1
            if b - a + 1 > args.max_function:
                long_functions.append((b - a + 1, f"{rel}:{a}", name))

    print(f"files over {args.max_file} lines: {len(long_files)} (of {n_files})")
    for lines, rel in sorted(long_files, reverse=True):
        print(f"  {lines:5d}  {rel}")
    print(f"functions over {args.max_function} lines: {len(long_functions)} (of {n_functions})")
    for lines, where, name in sorted(long_functions, reverse=True):
        print(f"  {lines:5d}  {where}  {name}")
    if args.report:
        return 0
    return 1 if long_files or long_functions else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
