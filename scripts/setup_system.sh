#!/usr/bin/env bash
# System packages the project needs beyond PyPI (a Vulkan driver for SAPIEN, espeak-ng for the
# speech tests, ...). Each need is one script in scripts/system.d/ that first checks whether it
# is met and installs only when it is not; a need that cannot be met here says so in one line.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
for step in "$here"/system.d/*.sh; do
  [ -e "$step" ] || continue
  bash "$step"
done
