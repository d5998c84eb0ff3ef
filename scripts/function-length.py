#!/usr/bin/env python3
"""Lists the C/C++ functions longer than a limit (default 80 lines); exit 1 if there is any.

    scripts/function-length.py [--max N] [--all] [DIR_OR_FILE ...]

With no paths it scans the library folders named in issue 18: mpqp/ explicit/ runtime/ grids/
tools/ (tests aside). A function's length counts the lines from the one holding its name to the
one holding its closing brace, both included, as a reader sees it on screen.

The scanner is a brace matcher, not a parser: it drops comments, string and character literals
and preprocessor lines, then classifies each '{' that opens outside any function. It relies on
the project's clang-format style (a function's signature ends with ')' and qualifiers before its
'{'); lambdas and local classes count towards the function that holds them, and a lambda is
also listed on its own ("lambda in NAME"): a long lambda is a long function. --all prints every
function with its length (to compare before and after a split).
"""
import argparse
import os
import re
import signal
import sys

DEFAULT_DIRS = ["mpqp", "explicit", "runtime", "grids", "tools"]
SUFFIXES = (".c", ".h", ".cpp", ".hpp", ".cc")
SCOPE_WORDS = re.compile(r"\b(namespace|class|struct|union|enum|extern)\b")
# What may stand between a parameter list's ')' and the body's '{'.
AFTER_PARAMS = re.compile(r"\)\s*((const|noexcept|override|final|mutable|&|&&)\s*|->[^;{}=]*)*$")
CTOR_INIT = re.compile(r"\)\s*(noexcept\s*)?:(?!:)")
# A lambda's introducer, parameters and specifiers just before its body's '{'.
LAMBDA_TAIL = re.compile(
    r"\[[^\[\]{};]*\]\s*(?:\((?:[^()]|\([^()]*\))*\))?\s*"
    r"(?:(?:mutable|constexpr|noexcept)\s*)*(?:->[^{};=]*)?$")


def lambda_start(text, i):
    """Where the lambda whose body opens at text[i] begins ('['), or None if it is no lambda."""
    window = text[max(0, i - 800) : i]
    m = LAMBDA_TAIL.search(window)
    if not m:
        return None
    start = i - len(window) + m.start()
    before = text[:start].rstrip()
    # An index (a[i] {), an array new (int[n]{}) or an attribute is no lambda: a lambda's '['
    # follows an operator, a bracket, a comma or 'return'.
    if before.endswith("return") or not before or not re.search(r"[\w)\]>]$", before):
        return start
    return None


def strip(text):
    """The text with comments, literals and preprocessor lines blanked; newlines kept."""
    out = []
    i, n = 0, len(text)
    line_start = True
    while i < n:
        c = text[i]
        if line_start and c == "#":
            # Preprocessor line, with its continuations.
            while i < n and not (text[i] == "\n" and text[i - 1] != "\\"):
                out.append("\n" if text[i] == "\n" else " ")
                i += 1
            continue
        if c == "\n":
            line_start = True
            out.append(c)
            i += 1
            continue
        if not c.isspace():
            line_start = False
        if text.startswith("//", i):
            while i < n and text[i] != "\n":
                out.append(" ")
                i += 1
        elif text.startswith("/*", i):
            end = text.find("*/", i + 2)
            end = n if end < 0 else end + 2
            out.append(re.sub(r"[^\n]", " ", text[i:end]))
            i = end
        elif c == "R" and text.startswith('R"', i) and (i == 0 or not text[i - 1].isalnum()):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            if m:
                end = text.find(")" + m.group(1) + '"', i)
                end = n if end < 0 else end + len(m.group(1)) + 2
                out.append('""' + re.sub(r"[^\n]", " ", text[i + 2 : end]))
                i = end
            else:
                out.append(c)
                i += 1
        elif c in "\"'":
            # A digit separator (1'000) is not a character literal.
            if c == "'" and i > 0 and text[i - 1].isalnum() and i + 1 < n and text[i + 1].isalnum():
                out.append(" ")
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(c + " " * (j - i - 1) + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def function_name(head):
    """The name before the parameter list of a signature ending in ')' plus qualifiers."""
    trailing = list(re.finditer(r"\)\s*(?:(?:const|noexcept|mutable)\s*)*->", head))
    if trailing:
        head = head[: trailing[-1].start() + 1]  # drop a trailing return type
    close = head.rfind(")")
    depth = 0
    for k in range(close, -1, -1):
        if head[k] == ")":
            depth += 1
        elif head[k] == "(":
            depth -= 1
            if depth == 0:
                m = re.search(r"((?:[\w~]+::)*(?:operator\s*[^\s(]+|operator\(\)|[\w~]+))\s*$",
                              head[:k])
                return m.group(1) if m else None
    return None


def functions(text):
    """(name, first line, last line) of each function defined in the stripped text."""
    found = []
    stack = []  # per open brace: "scope" (namespace, class...), "func", or "other"
    head_start = 0  # where the text since the last ';', '{' or '}' begins
    ctor = None  # (name, line) while a constructor's initializer list is being read
    line = 1
    start_line = {}
    for i, c in enumerate(text):
        if c == "\n":
            line += 1
        if c not in "{};":
            continue
        in_func = any(k != "scope" for k in stack)
        if c == ";":
            if not in_func:
                head_start, ctor = i + 1, None
            continue
        if c == "}":
            kind = stack.pop() if stack else "other"
            if kind == "func":
                name, first = start_line.pop(len(stack))
                found.append((name, first, line))
            if not any(k != "scope" for k in stack) and not (ctor and kind == "other"):
                head_start = i + 1
            continue
        # c == "{"
        if in_func:
            start = lambda_start(text, i)
            if start is not None:
                owner = next((start_line[d][0] for d in range(len(stack) - 1, -1, -1)
                              if d in start_line), "?")
                start_line[len(stack)] = ("lambda in " + owner, text.count("\n", 0, start) + 1)
                stack.append("func")
            else:
                stack.append("other")
            continue
        head = text[head_start:i]
        if ctor and re.search(r"[\w>]\s*$", head):
            stack.append("other")  # a member's brace initializer
            continue
        name = None
        if ctor:
            name = ctor[0]  # the body after a constructor's initializer list
        elif CTOR_INIT.search(head):
            name = function_name(head[: CTOR_INIT.search(head).start() + 1])
            if name and re.search(r"[\w>]\s*$", head):
                ctor = (name, line_of(text, head_start, name))
                stack.append("other")  # the first member's brace initializer
                continue
        elif AFTER_PARAMS.search(head) and "=" not in head.split("(")[0]:
            name = function_name(head)
        if name and not re.match(r"(if|for|while|switch|catch|return)$", name):
            first = ctor[1] if ctor else line_of(text, head_start, name)
            start_line[len(stack)] = (name, first)
            stack.append("func")
            ctor = None
        elif SCOPE_WORDS.search(head):
            stack.append("scope")
            ctor = None
        else:
            stack.append("other")
            ctor = None
        head_start = i + 1
    return found


def line_of(text, head_start, name):
    """The line of the name's last occurrence in the signature beginning at head_start."""
    k = text.find("(", text.rfind(name.split("::")[-1], 0, text.find("{", head_start)))
    pos = text.rfind(name.split("::")[-1], head_start, k if k >= 0 else None)
    return text.count("\n", 0, max(pos, head_start)) + 1


def is_test(path):
    base = os.path.basename(path)
    return base.startswith("test_") or "/tests/" in "/" + path or path.startswith("tests/")


def sources(paths):
    for p in paths:
        if os.path.isfile(p):
            yield p
            continue
        for root, _, files in os.walk(p):
            for f in sorted(files):
                full = os.path.join(root, f)
                if f.endswith(SUFFIXES) and not is_test(full):
                    yield full


SELF_TEST = r"""
namespace a {
constexpr int kTable[] = {1, 2,
                          3};
struct S {
  int f() const { return 1; }
  S(int x) : x_{x}, y_(2) {
    g([] { return 0; });
  }
  int x_, y_;
};
extern "C" {
int c_fn(void) {
  const char* s = "}{";
  const char* r = R"x({ ")x";
  return '{' + 1'000;
}
}
template <typename T>
auto h(T t) -> decltype(t) {
  if (t) {
    return t;
  }
  return t;
}
}  // namespace a
"""


def self_test():
    """The scanner on a snippet with the constructs it must get right; exit 1 on a mismatch."""
    want = [("f", 5, 5), ("S", 6, 8), ("lambda in S", 7, 7), ("c_fn", 12, 16), ("h", 19, 24)]
    got = sorted(functions(strip(SELF_TEST.lstrip("\n"))), key=lambda r: r[1])
    if got != want:
        print("self-test failed: got %s, expected %s" % (got, want), file=sys.stderr)
        return 1
    print("self-test passed")
    return 0


def main():
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # quiet when piped into head
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("paths", nargs="*", help="folders or files (default: %s)" % " ".join(DEFAULT_DIRS))
    ap.add_argument("--max", type=int, default=80, help="longest allowed function, in lines")
    ap.add_argument("--all", action="store_true", help="print every function with its length")
    ap.add_argument("--self-test", action="store_true", help="check the scanner on a snippet")
    a = ap.parse_args()
    if a.self_test:
        return self_test()
    os.chdir(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    rows = []
    for path in sources(a.paths or DEFAULT_DIRS):
        with open(path, encoding="utf-8", errors="replace") as f:
            for name, first, last in functions(strip(f.read())):
                rows.append((last - first + 1, path, first, name))
    long_ones = [r for r in rows if r[0] > a.max]
    for n, path, first, name in sorted(rows if a.all else long_ones, key=lambda r: (-r[0], r[1])):
        print("%s:%d: %s: %d lines" % (path, first, name, n))
    if long_ones:
        print("%d functions over %d lines" % (len(long_ones), a.max), file=sys.stderr)
    return 1 if long_ones else 0


if __name__ == "__main__":
    sys.exit(main())
