#!/usr/bin/env bash
# Graphviz's `dot`, for tree pictures (kejia render / kejia run --render FILE.svg). Optional:
# without it trees are still written as .dot text.
set -euo pipefail
if command -v dot >/dev/null 2>&1; then
  echo "30-graphviz: ok: $(dot -V 2>&1)"
  exit 0
fi
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
  echo "30-graphviz: graphviz is missing and cannot be installed here (needs root and apt-get); tree pictures fall back to .dot files." >&2
  exit 0
fi
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq graphviz >/dev/null 2>&1 \
  || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq graphviz >/dev/null; }
echo "30-graphviz: installed $(dot -V 2>&1)"
