#!/usr/bin/python3
"""Checks the links of the user documentation: README.md and docs/*.md.

    docs_links.py ROOT           check ROOT/README.md and ROOT/docs/*.md; exit 1 on a broken link
    docs_links.py --self-test    the checker against files with known good and bad links

Every Markdown link and image [text](target) outside code is checked, except http(s): and
mailto: targets: a relative path must exist (relative to the file that holds the link), and a
`#anchor` must name a heading of the target Markdown file (GitHub's rule: lower case, spaces
to '-', punctuation other than '-' and '_' dropped, repeats numbered -1, -2, ...) or an
explicit <a id="..."> / <a name="...">. ctest runs it as "docs: links and anchors".
"""
import pathlib
import re
import sys
import tempfile

LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^()\s>]*(?:\([^()\s]*\)[^()\s>]*)*)>?"
                  r"(?:\s+\"[^\"]*\")?\s*\)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
EXPLICIT = re.compile(r"<a\s+(?:id|name)\s*=\s*\"([^\"]+)\"", re.IGNORECASE)
FENCE = re.compile(r"^\s*(```|~~~)")


def prose_lines(text):
    """(line number, line) outside fenced code blocks, with inline code spans blanked."""
    fenced = False
    for n, line in enumerate(text.split("\n"), 1):
        if FENCE.match(line):
            fenced = not fenced
            continue
        if fenced:
            continue
        yield n, re.sub(r"`+[^`]*`+", lambda m: " " * len(m.group(0)), line)


def slug(heading):
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link's text only
    text = re.sub(r"<[^>]+>", "", text).replace("`", "").lower().strip()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path, cache={}):
    if path not in cache:
        seen, out = {}, set()
        text = path.read_text(encoding="utf-8")
        fenced = False
        for line in text.split("\n"):
            if FENCE.match(line):
                fenced = not fenced
                continue
            if fenced:
                continue
            out.update(EXPLICIT.findall(line))
            m = HEADING.match(line)
            if m:
                s = slug(m.group(2))
                k = seen.get(s, 0)
                seen[s] = k + 1
                out.add(s if k == 0 else f"{s}-{k}")
        cache[path] = out
    return cache[path]


def check_file(path, root):
    problems = []
    for n, line in prose_lines(path.read_text(encoding="utf-8")):
        for m in LINK.finditer(line):
            target = m.group(1)
            if re.match(r"^(https?:|mailto:)", target) or not target:
                continue
            file_part, _, anchor = target.partition("#")
            dest = (path.parent / file_part).resolve() if file_part else path.resolve()
            where = f"{path.relative_to(root)}:{n}: ({target})"
            if not dest.exists():
                problems.append(f"{where}: {file_part} does not exist")
                continue
            if anchor:
                if dest.is_dir() or dest.suffix.lower() != ".md":
                    problems.append(f"{where}: #{anchor} points into a file that is not Markdown")
                elif anchor not in anchors(dest):
                    problems.append(f"{where}: no heading or anchor #{anchor} in "
                                    f"{dest.relative_to(root) if root in dest.parents else dest}")
    return problems


def check(root):
    root = pathlib.Path(root).resolve()
    files = [root / "README.md"] + sorted((root / "docs").glob("*.md"))
    missing = [f for f in files if not f.exists()]
    problems = [f"{f}: missing" for f in missing]
    for f in files:
        if f.exists():
            problems += check_file(f, root)
    return files, problems


def self_test():
    with tempfile.TemporaryDirectory() as d:
        root = pathlib.Path(d)
        (root / "docs").mkdir()
        (root / "README.md").write_text(
            "# Top `code` title\n## Run files (HDF5)\n## Run files (HDF5)\n"
            "[a](docs/a.md) [b](docs/a.md#the-first-heading) [c](#run-files-hdf5-1)\n"
            "[d](#top-code-title) ![e](docs) [f](https://example.org/x#y)\n"
            "`[not a link](nowhere.md)`\n```\n[also not](nowhere.md)\n```\n", encoding="utf-8")
        (root / "docs" / "a.md").write_text(
            "# The first heading\n<a id=\"explicit\"></a>\n[back](../README.md#run-files-hdf5)\n"
            "[x](#explicit)\n", encoding="utf-8")
        files, problems = check(root)
        if problems:
            print("self-test: good links reported broken:\n  " + "\n  ".join(problems))
            return 1
        bad = ["[1](docs/b.md)", "[2](docs/a.md#nope)", "[3](#run-files-hdf5-2)",
               "[4](../a.md)", "![5](img.png)"]
        (root / "docs" / "c.md").write_text("# C\n" + "\n".join(bad) + "\n", encoding="utf-8")
        files, problems = check(root)
        if len(problems) != len(bad):
            print(f"self-test: {len(bad)} broken links, {len(problems)} reported:\n  "
                  + "\n  ".join(problems))
            return 1
    print(f"self-test: good links pass, {len(bad)} broken links of {len(bad)} reported")
    return 0


def main(argv):
    if argv[1:] == ["--self-test"]:
        return self_test()
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    files, problems = check(argv[1])
    if problems:
        print("broken links:\n  " + "\n  ".join(problems))
        return 1
    print(f"{len(files)} files, every relative link and anchor resolves")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
