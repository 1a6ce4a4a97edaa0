#!/usr/bin/env bash
# A non-editable install works away from the checkout (issue 35): a fresh venv, `pip install .` (a wheel built
# from this tree, package data included), then `neoflyby --version`, `neoflyby info` and `neoflyby config-doc`
# from another directory. Prints the transcript; exits non-zero on the first failure. Usage: scripts/ci/install_check.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$(pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 -m venv "$tmp/venv"
# build from a copy of the tree (tracked and new files, links kept), so the build leaves nothing in the checkout
mkdir "$tmp/src"
git ls-files -co --exclude-standard -z | tar --null -T - -cf - | tar -xf - -C "$tmp/src"
echo "\$ pip install . -c constraints.txt   (fresh venv $tmp/venv, not editable, from a copy of the tree)"
# (pipefail: a failed install stops here; the filter only drops pip's notes about absent index folders)
"$tmp/venv/bin/pip" install -q "$tmp/src" -c "$repo/constraints.txt" 2>&1 | { grep -v "is ignored" || true; }
rm -rf "$tmp/src"
cd "$tmp"
echo "\$ cd $tmp"
loc=$("$tmp/venv/bin/python" -c "import neoflyby, os; print(os.path.dirname(neoflyby.__file__))")
echo "neoflyby imported from $loc"
case "$loc" in "$repo"*) echo "FAIL: imported from the checkout, not the installed wheel"; exit 1;; esac
echo "\$ neoflyby --version"; "$tmp/venv/bin/neoflyby" --version
echo "\$ neoflyby info"; "$tmp/venv/bin/neoflyby" info > info.json
"$tmp/venv/bin/python" - <<'PY'
import json
d = json.load(open("info.json"))
env = d["environment"]
assert env["commit"] == "not a git checkout", env["commit"]   # an installed wheel is not a checkout
assert env["packages"]["numpy"] and d["ephemeris"]["sha256"], d
print(json.dumps({k: d[k] for k in ("neoflyby", "leap_seconds_expire_utc")} | {"environment": env}, indent=1))
PY
echo "\$ neoflyby config-doc | head -5"
"$tmp/venv/bin/neoflyby" config-doc > config-doc.md
head -5 config-doc.md
grep -q "impulsive.dv_max_ms" config-doc.md
echo "install check: OK"
