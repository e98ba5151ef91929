#!/usr/bin/env bash
# The documentation against the code: each tool page lists exactly what the tool's --help prints, the README
# stays short and its library example is the one the packaging test builds, its links lead somewhere, and no
# tracked file reads like a work log ("session N").
# Usage: docs_test.sh BIN_DIR
set -u
bin=$1
root=$(cd "$(dirname "$0")/../.." && pwd)
source "$(dirname "$0")/test_lib.sh"
/usr/bin/python3 "$root/tools/docs/tool_pages.py" "$bin" --check || fail "tool pages differ from --help"
lines=$(wc -l <"$root/README.md")
((lines <= 250)) || fail "README.md has $lines lines (at most 250)"
/usr/bin/python3 - "$root" <<'PY' || fail "README's library example or links"
import os, re, sys
root = sys.argv[1]
readme = open(os.path.join(root, "README.md")).read()
example = open(os.path.join(root, "docs/examples/plan_grasps.cpp")).read()
block = re.search(r"```cpp\n(.*?)```", readme, re.S).group(1)
for line in block.splitlines():
    if line.startswith("// docs/examples"):
        continue
    assert line.strip() in example, f"README example line not in docs/examples/plan_grasps.cpp: {line!r}"
def links(text):
    return re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", re.sub(r"```.*?```", "", text, flags=re.S))
for target in links(readme):
    if "://" not in target:
        assert os.path.exists(os.path.join(root, target)), f"README links to {target}, which does not exist"
for page in os.listdir(os.path.join(root, "docs")):
    if page.endswith(".md"):
        text = open(os.path.join(root, "docs", page)).read()
        for target in links(text):
            if "://" not in target:
                assert os.path.exists(os.path.join(root, "docs", target)), f"docs/{page} links to {target}"
PY
if git -C "$root" rev-parse --git-dir >/dev/null 2>&1; then
  if git -C "$root" grep -n -i -E "sessions? [0-9]+" -- . >"$tmp/worklog" 2>/dev/null; then
    fail "work-log words in tracked files: $(head -5 "$tmp/worklog")"
  fi
else
  echo "docs_test: not a git checkout; the work-log check is skipped"
fi
finish docs_test
