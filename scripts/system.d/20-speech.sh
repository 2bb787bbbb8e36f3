#!/usr/bin/env bash
# espeak-ng: the speech tests (tests/nlu/test_speech.py) synthesise their WAV files with it.
# pocketsphinx itself (and its en-us model) comes from PyPI, so nothing else is needed here.
set -euo pipefail
command -v espeak-ng >/dev/null 2>&1 && exit 0
if [ "$(id -u)" -ne 0 ]; then
  echo "scripts/system.d/20-speech.sh: espeak-ng is missing and installing it needs root: run 'sudo apt-get install espeak-ng' (or run this script as root)." >&2
  exit 1
fi
command -v apt-get >/dev/null 2>&1 || { echo "scripts/system.d/20-speech.sh: espeak-ng is missing and there is no apt-get here: install espeak-ng with this system's package manager." >&2; exit 1; }
(apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq espeak-ng >/dev/null) \
  || { echo "scripts/system.d/20-speech.sh: apt-get could not install espeak-ng (see the messages above)." >&2; exit 1; }
command -v espeak-ng >/dev/null 2>&1
