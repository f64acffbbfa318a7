#!/usr/bin/env bash
# The `jetson` preset without a Jetson sysroot: Debian's aarch64 cross compiler (installed), and
# the arm64 libraries the robot build links, unpacked (dpkg -x, not installed) into
# .deps-aarch64/ of this checkout. Unpacking matters: libyaml-cpp-dev is not Multi-Arch: same, so
# installing its :arm64 package would remove the build host's own. Idempotent; installing needs
# root (or sudo). Kept out of install_deps.sh: only the cross build (CI, release) needs it.
set -euo pipefail
cd "$(dirname "$0")/.."

HOST_PACKAGES=(g++-aarch64-linux-gnu)
TARGET_PACKAGES=(libyaml-cpp-dev libyaml-cpp0.7 libmodbus-dev libmodbus5 zlib1g-dev zlib1g)
DEPS=.deps-aarch64

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
updated=0
if ! dpkg --print-foreign-architectures | grep -qx arm64; then
  # Lets apt download arm64 packages; nothing of arm64 is installed by this script.
  $SUDO dpkg --add-architecture arm64
  $SUDO apt-get update -qq
  updated=1
fi
missing=()
for p in "${HOST_PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install_cross_deps: installing ${missing[*]}"
  if [ "$updated" -eq 0 ]; then $SUDO apt-get update -qq; updated=1; fi
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

stamp="$DEPS/.packages"
want="${TARGET_PACKAGES[*]}"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  echo "install_cross_deps: $DEPS up to date"
  exit 0
fi
dl="$(mktemp -d)"
trap 'rm -rf "$dl"' EXIT
args=()
for p in "${TARGET_PACKAGES[@]}"; do args+=("$p:arm64"); done
if ! (cd "$dl" && apt-get download -qq "${args[@]}" 2>/dev/null); then
  # The package lists may predate the arm64 architecture or be stale.
  $SUDO apt-get update -qq
  (cd "$dl" && apt-get download -qq "${args[@]}")
fi
rm -rf "$DEPS"
mkdir -p "$DEPS"
for deb in "$dl"/*.deb; do dpkg -x "$deb" "$DEPS"; done
# Absolute symlinks (libz.so -> /lib/aarch64-linux-gnu/libz.so.1...) point into the build host;
# re-point them inside the unpacked tree.
root="$(cd "$DEPS" && pwd)"
while IFS= read -r -d '' link; do
  target="$(readlink "$link")"
  case "$target" in /*) ln -sfn "$root$target" "$link" ;; esac
done < <(find "$DEPS" -type l -print0)
echo "$want" > "$stamp"
echo "install_cross_deps: unpacked ${TARGET_PACKAGES[*]} (arm64) into $DEPS"
