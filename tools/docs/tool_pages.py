#!/usr/bin/python3
"""Keeps each tool page's option list (docs/tools/TOOL.md, the ```text block under "## Options") equal to what
the tool's --help prints.

usage: tools/docs/tool_pages.py BIN_DIR [--check]
--check: change nothing; exit 1 naming every page whose list differs from --help, or that lacks an option.
"""
import pathlib
import re
import subprocess
import sys

TOOLS = ["vhgrasp-plan", "vhgrasp-segment", "vhgrasp-fuse", "vhgrasp-score", "vhgrasp-quality", "vhgrasp-sim",
         "vhgrasp-eval", "vhgrasp-datagen", "vhgrasp-objects", "vhgrasp-synth"]
BLOCK = re.compile(r"(## Options\n\n[^\n]*\n\n```text\n)(.*?)(\n```)", re.S)


def main():
    if len(sys.argv) not in (2, 3) or (len(sys.argv) == 3 and sys.argv[2] != "--check"):
        print(__doc__, file=sys.stderr)
        return 1
    bin_dir, check = pathlib.Path(sys.argv[1]), len(sys.argv) == 3
    docs = pathlib.Path(__file__).resolve().parents[2] / "docs" / "tools"
    bad = []
    for tool in TOOLS:
        page = docs / f"{tool}.md"
        if not page.exists():
            bad.append(f"{page}: missing")
            continue
        help_text = subprocess.run([str(bin_dir / tool), "--help"], capture_output=True, text=True).stdout.rstrip()
        help_text = re.sub(r"^Usage: \S*?(vhgrasp-[a-z]+)", r"Usage: \1", help_text, flags=re.M)  # not the path
        text = page.read_text()
        m = BLOCK.search(text)
        if not m:
            bad.append(f"{page}: no '## Options' text block")
            continue
        if m.group(2) == help_text:
            continue
        if check:
            missing = sorted(set(re.findall(r"--[a-z][a-z0-9_]*", help_text)) - set(re.findall(r"--[a-z][a-z0-9_]*", text)))
            bad.append(f"{page}: the option list differs from {tool} --help" +
                       (f" (missing {', '.join(missing)})" if missing else "") + "; run tools/docs/tool_pages.py BIN_DIR")
        else:
            page.write_text(text[:m.start(2)] + help_text + text[m.end(2):])
            print(f"updated {page}")
    for b in bad:
        print(b, file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
