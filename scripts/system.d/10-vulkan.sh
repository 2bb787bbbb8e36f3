#!/usr/bin/env bash
# A Vulkan driver SAPIEN can render with, on a machine with no GPU: Mesa's lavapipe (llvmpipe).
#
# SAPIEN 3 needs the device extension VK_KHR_external_semaphore_fd, which lavapipe has from Mesa
# 24.3 on. Debian 12's own mesa-vulkan-drivers (22.3) lacks it ("failed to find a rendering
# device"); bookworm-backports has 25.x. Debian 13's stock package is new enough.
#
# Runs before the venv exists, so the check needs nothing but dpkg: mesa-vulkan-drivers >= 24.3
# and libvulkan1 installed. Installs only when that check fails. The backports mirror is the one
# already configured for the main suite (read from the apt sources, never written here).
set -euo pipefail

need_mesa="24.3"
say() { echo "10-vulkan: $*"; }

installed_version() {
  dpkg-query -W -f='${db:Status-Status} ${Version}\n' "$1" 2>/dev/null | awk '$1 == "installed" {print $2}'
}

met() {
  local mesa vk
  mesa="$(installed_version mesa-vulkan-drivers)"
  vk="$(installed_version libvulkan1)"
  [ -n "$mesa" ] && [ -n "$vk" ] && dpkg --compare-versions "$mesa" ge "$need_mesa"
}

if ! command -v dpkg-query >/dev/null 2>&1 || [ ! -r /etc/os-release ]; then
  echo "10-vulkan: not a Debian system: install Mesa's Vulkan driver (lavapipe, Mesa >= $need_mesa) and the Vulkan loader by hand." >&2
  exit 1
fi
. /etc/os-release
if [ "${ID:-}" != "debian" ]; then
  echo "10-vulkan: ${PRETTY_NAME:-this system} is not Debian: install Mesa's Vulkan driver (lavapipe, Mesa >= $need_mesa) and the Vulkan loader by hand." >&2
  exit 1
fi

if met; then
  say "ok: mesa-vulkan-drivers $(installed_version mesa-vulkan-drivers), libvulkan1 $(installed_version libvulkan1)"
  exit 0
fi

if [ "$(id -u)" != 0 ]; then
  echo "10-vulkan: SAPIEN needs mesa-vulkan-drivers >= $need_mesa and libvulkan1, which are missing, and installing them needs root: run 'sudo bash $0'." >&2
  exit 1
fi

export DEBIAN_FRONTEND=noninteractive
case "${VERSION_CODENAME:-}" in
  bookworm)
    # The mirror URI of the main suite, from deb822 sources or the one-line format.
    uri=""
    for f in /etc/apt/sources.list.d/*.sources; do
      [ -r "$f" ] || continue
      uri="$(awk '
        /^[[:space:]]*$/ { if (u != "" && s ~ /(^|[[:space:]])bookworm([[:space:]]|$)/) { print u; exit } u = ""; s = "" ; next }
        /^URIs:/ { u = $2 }
        /^Suites:/ { s = $0 }
        END { if (u != "" && s ~ /(^|[[:space:]])bookworm([[:space:]]|$)/) print u }' "$f" | head -n1)"
      [ -n "$uri" ] && break
    done
    if [ -z "$uri" ]; then
      for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
        [ -r "$f" ] || continue
        uri="$(awk '$1 == "deb" { i = 2; if ($2 ~ /^\[/) { while ($i !~ /\]$/) i++; i++ } if ($(i+1) == "bookworm") { print $i; exit } }' "$f")"
        [ -n "$uri" ] && break
      done
    fi
    if [ -z "$uri" ]; then
      echo "10-vulkan: found no apt source for Debian bookworm to take the bookworm-backports mirror from." >&2
      exit 1
    fi
    if ! grep -rqs 'bookworm-backports' /etc/apt/sources.list /etc/apt/sources.list.d/; then
      say "adding bookworm-backports from $uri"
      cat > /etc/apt/sources.list.d/kejia-bookworm-backports.sources <<SRC
Types: deb
URIs: $uri
Suites: bookworm-backports
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SRC
    fi
    apt-get update -qq
    apt-get install -y -qq -t bookworm-backports mesa-vulkan-drivers libvulkan1 vulkan-tools
    ;;
  *)
    apt-get update -qq
    apt-get install -y -qq mesa-vulkan-drivers libvulkan1 vulkan-tools
    ;;
esac

if met; then
  say "installed mesa-vulkan-drivers $(installed_version mesa-vulkan-drivers), libvulkan1 $(installed_version libvulkan1)"
else
  echo "10-vulkan: installed mesa-vulkan-drivers $(installed_version mesa-vulkan-drivers), older than the $need_mesa SAPIEN needs." >&2
  exit 1
fi
