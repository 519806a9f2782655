#!/usr/bin/env python3
"""Check the relative links and #anchors of README.md and docs/*.md.

Every link [text](target) and image ![alt](target) outside code blocks and code spans whose
target is not a URL is resolved against the file's directory: the file must exist, and an
`#anchor` must be one of the target Markdown file's heading anchors, made as GitHub makes
them (lowercase; every character but letters, digits, marks, '_', '-' and space dropped;
spaces to '-'; a repeated anchor gets -1, -2, …).

    python3 scripts/check-doc-links.py [--allow-missing docs/x.md …] [FILE.md …]

Exit status 1 if any link is broken. `--allow-missing` names files that may not exist yet
(pages another change adds); links to them are listed but not counted as broken.
"""

import re
import sys
import unicodedata
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINK = re.compile(r"!?\[((?:[^\[\]]|\[[^\[\]]*\])*)\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")


def strip_code(text):
    """Blank out fenced code blocks and inline code spans, keeping line numbers."""
    out, fence = [], None
    for line in text.split("\n"):
        m = re.match(r"^\s*(`{3,}|~{3,})", line)
        if fence:
            if m and m.group(1)[0] == fence[0] and len(m.group(1)) >= len(fence):
                fence = None
            out.append("")
            continue
        if m:
            fence = m.group(1)
            out.append("")
            continue
        out.append(re.sub(r"(`+)(.+?)\1", lambda s: " " * len(s.group(0)), line))
    return out


def slug(heading):
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # links → their text
    text = text.replace("`", "").strip().lower()
    keep = []
    for ch in text:
        cat = unicodedata.category(ch)
        if ch in "_- " or cat[0] in "LMN" or cat == "Pc":
            keep.append(ch)
    return "".join(keep).replace(" ", "-")


def anchors(path):
    seen, result = {}, set()
    fence = None
    for line in path.read_text(encoding="utf-8").split("\n"):
        m = re.match(r"^\s*(`{3,}|~{3,})", line)
        if fence:
            if m and m.group(1)[0] == fence[0] and len(m.group(1)) >= len(fence):
                fence = None
            continue
        if m:
            fence = m.group(1)
            continue
        h = re.match(r"^ {0,3}#{1,6}\s+(.*?)\s*#*\s*$", line)
        if h:
            s = slug(h.group(1))
            n = seen.get(s, 0)
            seen[s] = n + 1
            result.add(s if n == 0 else f"{s}-{n}")
    return result


def main(argv):
    allow, files = set(), []
    it = iter(argv)
    for a in it:
        if a == "--allow-missing":
            allow.add((ROOT / next(it)).resolve())
        else:
            files.append(Path(a))
    if not files:
        files = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
    cache, broken, pending, checked = {}, 0, 0, 0
    for f in files:
        f = f.resolve()
        for no, line in enumerate(strip_code(f.read_text(encoding="utf-8")), 1):
            for m in LINK.finditer(line):
                target = m.group(2)
                if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):
                    continue  # http:, https:, mailto:
                checked += 1
                path, _, frag = target.partition("#")
                dest = (f.parent / path).resolve() if path else f
                where = f"{f.relative_to(ROOT)}:{no}: {target}"
                if not dest.exists():
                    if dest in allow:
                        pending += 1
                        print(f"{where}: not there yet (allowed)")
                    else:
                        broken += 1
                        print(f"{where}: no such file")
                    continue
                if frag:
                    if dest.suffix != ".md":
                        broken += 1
                        print(f"{where}: anchor into a file that is not Markdown")
                        continue
                    if dest not in cache:
                        cache[dest] = anchors(dest)
                    if frag not in cache[dest]:
                        broken += 1
                        print(f"{where}: no heading with anchor #{frag}")
    names = ", ".join(str(Path(f).resolve().relative_to(ROOT)) for f in files)
    print(f"{checked} relative links in {names}: {broken} broken, {pending} to pages not there yet")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
