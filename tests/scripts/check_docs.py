#!/usr/bin/python3
# SPDX-License-Identifier: BSD-3-Clause
"""The user documentation cannot rot: every shell block of README.md and docs/*.md marked
runnable is run against the built ddpd, and the pages are checked for broken relative links,
for a README longer than 300 lines and for diary text (issue or session numbers, dates).

A runnable block is a fenced block opened with ```bash on the line right after a line
<!-- runnable -->. Each runs with `bash -euo pipefail` in a fresh temporary directory holding
copies of the source tree's configs/, data/ and scripts/, with build/ddpd a symbolic link to
DDPD_BINARY, `ddpd` resolving to it on PATH and DDPD set to it, for at most 120 s. (`python3`
is Debian's /usr/bin/python3 there when it exists, the interpreter scripts/ are written for.)

A tutorial's later steps use the files of earlier ones: a block marked
<!-- runnable: continued --> runs, in its own fresh directory, after the runnable blocks of the
same page before it (back to the last one marked plain <!-- runnable -->), so each step is
checked as a reader who followed the page meets it.

Usage: check_docs.py DDPD_BINARY SOURCE_DIR"""

import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unicodedata

TIMEOUT_S = 120
MAX_README_LINES = 300
FORBIDDEN = (
    (re.compile(r"\bissues?\s+#?\d+", re.I), "an issue number"),
    (re.compile(r"\bsessions?\s+\d+", re.I), "a session number"),
    (re.compile(r"\b20\d\d-\d\d-\d\d\b"), "a date"),
)

ddpd, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
failures = []


def check(condition, what):
    print(("ok:   " if condition else "FAIL: ") + what)
    if not condition:
        failures.append(what)


pages = [os.path.join(source, "README.md")] + sorted(glob.glob(os.path.join(source, "docs", "*.md")))
texts = {p: open(p, encoding="utf-8").read() for p in pages}


def rel(path):
    return os.path.relpath(path, source)


# --- README length -------------------------------------------------------------------------
readme_lines = texts[pages[0]].count("\n")
check(readme_lines <= MAX_README_LINES, f"README.md has {readme_lines} lines (at most {MAX_README_LINES})")

# --- no diary text -------------------------------------------------------------------------
for page, text in texts.items():
    found = []
    for number, line in enumerate(text.splitlines(), 1):
        for pattern, what in FORBIDDEN:
            for match in pattern.finditer(line):
                found.append(f"{rel(page)}:{number}: {what}: '{match.group(0)}'")
    check(not found, f"{rel(page)}: no issue numbers, session numbers or dates" +
          ("".join("\n      " + f for f in found)))


# --- relative links and their anchors ------------------------------------------------------
def slug(heading):
    """GitHub's anchor of a heading: lower case, markup and punctuation dropped, spaces to -."""
    text = re.sub(r"`|\*\*|__", "", heading.strip()).lower()
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)
    kept = "".join(c for c in text if c in " -_" or unicodedata.category(c)[0] in "LN")
    return kept.replace(" ", "-")


def anchors(text):
    seen, result = {}, set()
    in_fence = False
    for line in text.splitlines():
        if line.startswith("```"):
            in_fence = not in_fence
        if in_fence:
            continue
        match = re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
        if match:
            base = slug(match.group(1))
            count = seen.get(base, 0)
            seen[base] = count + 1
            result.add(base if count == 0 else f"{base}-{count}")
    return result


def links(text):
    """(line, target) of every inline Markdown link outside code."""
    in_fence = False
    for number, line in enumerate(text.splitlines(), 1):
        if line.startswith("```"):
            in_fence = not in_fence
            continue
        if in_fence:
            continue
        line = re.sub(r"`[^`]*`", "", line)
        for match in re.finditer(r"\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)", line):
            yield number, match.group(1)


anchor_cache = {}
for page, text in texts.items():
    broken = []
    for number, target in links(text):
        if re.match(r"[a-z][a-z0-9+.-]*:", target, re.I):
            continue  # http:, https:, mailto:
        path, _, anchor = target.partition("#")
        resolved = os.path.normpath(os.path.join(os.path.dirname(page), path)) if path else page
        if not resolved.startswith(source + os.sep) and resolved != source:
            broken.append(f"{rel(page)}:{number}: {target} leaves the source tree")
            continue
        if not os.path.exists(resolved):
            broken.append(f"{rel(page)}:{number}: {target} does not exist")
            continue
        if anchor and resolved.endswith(".md"):
            if resolved not in anchor_cache:
                anchor_cache[resolved] = anchors(open(resolved, encoding="utf-8").read())
            if anchor not in anchor_cache[resolved]:
                broken.append(f"{rel(page)}:{number}: {target}: no heading with anchor #{anchor}")
    check(not broken, f"{rel(page)}: every relative link points to an existing file and heading" +
          "".join("\n      " + b for b in broken))

# Nothing a user lacks: no path in the text (links, code spans, prose) that climbs out of the
# source tree.
for page, text in texts.items():
    leaving = []
    for match in re.finditer(r"(?:\.\./)+[\w.-]+", text):
        resolved = os.path.normpath(os.path.join(os.path.dirname(page), match.group(0)))
        if not resolved.startswith(source + os.sep):
            leaving.append(match.group(0))
    check(not leaving, f"{rel(page)}: cites nothing outside the repository" +
          "".join("\n      " + p for p in leaving))


# --- runnable blocks -----------------------------------------------------------------------
MARKERS = {"<!-- runnable -->": False, "<!-- runnable: continued -->": True}


def runnable_blocks(text):
    """(line of the opening fence, script, continued) of every block marked runnable."""
    lines = text.splitlines()
    i = 0
    while i < len(lines):
        marker = lines[i].strip()
        if marker in MARKERS:
            if i + 1 < len(lines) and lines[i + 1].strip() == "```bash":
                start = i + 2
                end = start
                while end < len(lines) and lines[end].strip() != "```":
                    end += 1
                yield i + 2, "\n".join(lines[start:end]) + "\n", MARKERS[marker]
                i = end
            else:
                yield i + 1, None, False  # a marker without a ```bash block right after it
        elif marker.startswith("<!-- runnable"):
            yield i + 1, None, False  # a misspelt marker
        i += 1


def prepare(directory):
    for name in ("configs", "data", "scripts"):
        shutil.copytree(os.path.join(source, name), os.path.join(directory, name), symlinks=True)
    os.makedirs(os.path.join(directory, "build"))
    os.symlink(ddpd, os.path.join(directory, "build", "ddpd"))
    bindir = os.path.join(directory, ".bin")
    os.makedirs(bindir)
    os.symlink(ddpd, os.path.join(bindir, "ddpd"))
    if os.path.exists("/usr/bin/python3"):
        os.symlink("/usr/bin/python3", os.path.join(bindir, "python3"))
    return bindir


total = 0
for page, text in texts.items():
    earlier = []  # the page's blocks a continued block runs after
    for line, script, continued in runnable_blocks(text):
        where = f"{rel(page)}:{line}"
        if script is None:
            check(False, f"{where}: a '<!-- runnable -->' marker not followed by a ```bash block")
            continue
        total += 1
        if not continued:
            earlier = []
        setup = "".join(f"# --- the block at {rel(page)}:{at}\n{body}" for at, body in earlier)
        earlier.append((line, script))
        script = setup + f"# --- the block at {where}\n" + script
        with tempfile.TemporaryDirectory(prefix="check_docs_") as tmp:
            bindir = prepare(tmp)
            env = dict(os.environ, PATH=bindir + os.pathsep + os.environ.get("PATH", ""), DDPD=ddpd,
                       MPLBACKEND="Agg", HOME=tmp)
            env.pop("CI", None)
            with open(os.path.join(tmp, ".block.sh"), "w") as f:
                f.write(script)
            try:
                done = subprocess.run(["bash", "-euo", "pipefail", ".block.sh"], cwd=tmp, env=env,
                                      capture_output=True, text=True, timeout=TIMEOUT_S)
                status, output = done.returncode, (done.stdout + done.stderr)
            except subprocess.TimeoutExpired as e:
                status = f"timeout after {TIMEOUT_S} s"
                output = ((e.stdout or b"") + (e.stderr or b"")).decode(errors="replace")
        detail = "" if status == 0 else f" (exit {status})\n" + "\n".join(
            "      | " + l for l in output.strip().splitlines()[-15:])
        check(status == 0, f"{where}: runnable block runs{detail}")
check(total > 0, f"{total} runnable blocks found")

print(f"check_docs.py: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
