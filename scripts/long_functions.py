#!/usr/bin/python3
"""List C++ function bodies and class data members above a limit.

Usage: scripts/long_functions.py [--limit 120] [--members 30] [DIR ...]
(default DIRs: engine kernels tools). Exit 1 when something is over a limit.

A function is a brace block opened at namespace or class scope right after a
parameter list ")" (with optional const/noexcept/override/-> trailing type or
a constructor's initialiser list). Its length is the number of lines from the
line with its name to the closing brace, as a reader sees it. Lambdas and
nested blocks count towards their enclosing function. Data members are the
declarations ending in ";" at class scope that are neither functions, types,
using-declarations nor static constants. A brace-matching scan, not a
compiler: it is checked on this code base, not on every C++ there is.

Closed-form kernels may reach 150 lines when the comment block right above the
function's signature says "closed form" and why it stays whole (issue 27).
"""
import argparse
import os
import re
import sys

KERNEL_LIMIT = 150


def strip_code(text):
    """Blank out comments, string and char literals, keeping newlines."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = text.find(")" + m.group(1) + '"', i) if m else -1
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + re.sub(r"[^\n]", " ", text[i + 1:j]) + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


FUNC_TAIL = re.compile(
    r"\)\s*(const\s*)?(noexcept(\s*\([^)]*\))?\s*)?(override\s*|final\s*)*"
    r"(->\s*[\w:<>,\s*&]+)?\s*$")
CTOR_INIT = re.compile(r"\)\s*(noexcept\s*)?:\s*[\w:]+\s*[({]", re.S)
CONTROL = re.compile(r"\b(if|for|while|switch|catch|return)\s*\($")
CLASS_HEAD = re.compile(r"\b(class|struct|union)\s+[\w:]+[^;(){}]*$")


def function_name(head):
    """The name before the parameter list of a definition's head."""
    depth = 0
    for k in range(len(head) - 1, -1, -1):
        ch = head[k]
        if ch == ")":
            depth += 1
        elif ch == "(":
            depth -= 1
            if depth == 0:
                m = re.search(r"([~\w:]+(operator\W+)?)\s*$", head[:k])
                return m.group(1) if m else None, k
    return None, -1


def scan(path, limit, member_limit):
    raw = open(path, encoding="utf-8", errors="replace").read()
    text = strip_code(raw)
    raw_lines = raw.split("\n")
    findings = []
    # Stack of scopes: ("ns"|"class"|"func"|"block", start offset, name, members)
    stack = []
    stmt_start = 0
    i = 0
    line_of = lambda off: text.count("\n", 0, off) + 1
    while i < len(text):
        c = text[i]
        if c == "{":
            head = text[stmt_start:i]
            in_func = any(s[0] == "func" for s in stack)
            kind = "block"
            name = None
            if not in_func:
                h = head.rstrip()
                if re.search(r"\bnamespace\b[^;]*$", h) or re.search(r'extern\s+"C"\s*$', h):
                    kind = "ns"
                elif CLASS_HEAD.search(h) and "(" not in h.split("class")[-1].split("struct")[-1]:
                    kind = "class"
                    name = re.search(r"\b(?:class|struct|union)\s+(\w+)", h).group(1)
                elif re.search(r"\benum\b", h) or h.endswith("=") or h.endswith("return"):
                    kind = "block"
                elif FUNC_TAIL.search(h) or CTOR_INIT.search(h):
                    ctor = CTOR_INIT.search(h)
                    fname, paren = function_name(h[:ctor.start() + 1] if ctor else h)
                    if fname and not CONTROL.search(h[:paren + 1]):
                        kind = "func"
                        name = fname
                        # the line holding the name
                        pos = h.rfind(fname, 0, paren + 1)
                        name_line = line_of(stmt_start + pos)
            stack.append([kind, i, name, 0, name_line if kind == "func" else line_of(i)])
            stmt_start = i + 1
        elif c == "}":
            if stack:
                kind, off, name, members, first = stack.pop()
                last = line_of(i)
                if kind == "func":
                    length = last - first + 1
                    # The comment block right above the signature.
                    k, above = first - 2, ""
                    while k >= 0 and raw_lines[k].lstrip().startswith("//"):
                        above += " " + raw_lines[k].lstrip("/ ").lower()
                        k -= 1
                    cap = KERNEL_LIMIT if "closed form" in above else limit
                    if length > cap:
                        findings.append((length, f"{path}:{first}", name, "lines"))
                elif kind == "class" and members > member_limit:
                    findings.append((members, f"{path}:{first}", name, "data members"))
            stmt_start = i + 1
        elif c == ";":
            if stack and stack[-1][0] == "class":
                decl = text[stmt_start:i].strip()
                decl = re.sub(r"^(public|private|protected)\s*:", "", decl).strip()
                if (decl and "(" not in decl.split("=")[0] and
                        not re.match(r"(using|typedef|friend|static|enum|class|struct|template)\b", decl)
                        and not re.match(r"(constexpr|inline)\b", decl)):
                    # int a, b; counts two members
                    stack[-1][3] += 1 + decl.split("=")[0].count(",") - decl.count("<") if "<" not in decl else 1
            stmt_start = i + 1
        elif c == ":" and stack and stack[-1][0] == "class":
            seg = text[stmt_start:i + 1].strip()
            if re.fullmatch(r"(public|private|protected)\s*:", seg):
                stmt_start = i + 1
        i += 1
    return findings


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--limit", type=int, default=120)
    ap.add_argument("--members", type=int, default=30)
    ap.add_argument("--root", default=os.path.join(os.path.dirname(__file__), ".."))
    ap.add_argument("dirs", nargs="*", default=["engine", "kernels", "tools"])
    a = ap.parse_args()
    findings = []
    for d in a.dirs:
        for base, _, files in os.walk(os.path.join(a.root, d)):
            for f in sorted(files):
                if f.endswith((".cpp", ".h", ".hpp")):
                    findings += scan(os.path.join(base, f), a.limit, a.members)
    for size, where, name, what in sorted(findings, reverse=True):
        print(f"{size:5d} {what:12s} {name:40s} {os.path.relpath(where.split(':')[0], a.root)}:{where.split(':')[1]}")
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
