#!/usr/bin/env bash
# Installs what the browser test (tests/test_browser.py, pytest -m browser) needs beyond the Python packages:
# Debian's chromium and chromium-driver, with apt-get (root), only when missing. Prints the versions.
set -euo pipefail
missing=()
command -v chromium >/dev/null 2>&1 || missing+=(chromium)
command -v chromedriver >/dev/null 2>&1 || missing+=(chromium-driver)
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    echo "browser_deps: ${missing[*]} missing and not root: install them with apt-get (Debian: chromium chromium-driver)" >&2
    exit 2
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -q "${missing[@]}" >/dev/null 2>&1 || { apt-get update -q >/dev/null && apt-get install -y -q "${missing[@]}" >/dev/null; }
fi
echo "browser_deps: $(chromium --version 2>/dev/null | head -1); $(chromedriver --version 2>/dev/null | head -1)"
