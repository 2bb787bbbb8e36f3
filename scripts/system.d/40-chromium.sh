#!/usr/bin/env bash
# Debian's chromium: the web viewer's tests (tests/viewer/) drive it headless over the DevTools
# protocol (no browser is downloaded at run time). Without it those tests skip with a reason;
# CI has it.
set -euo pipefail
found() { command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1; }
if found; then
  echo "40-chromium: ok: $( (chromium --version || chromium-browser --version) 2>/dev/null | head -1)"
  exit 0
fi
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
  echo "40-chromium: chromium is missing and cannot be installed here (needs root and apt-get): install Debian's chromium package for the viewer's browser tests (they skip without it)." >&2
  exit 0
fi
export DEBIAN_FRONTEND=noninteractive
apt-get install -y -qq --no-install-recommends chromium >/dev/null 2>&1 \
  || { apt-get update -qq && apt-get install -y -qq --no-install-recommends chromium >/dev/null; } \
  || { echo "40-chromium: apt-get could not install chromium (see the messages above); the viewer's browser tests will skip." >&2; exit 0; }
echo "40-chromium: installed $(chromium --version 2>/dev/null | head -1)"
