#!/usr/bin/env bash
# The README's two commands on a fresh Debian 12 machine:
#   ./.ci/dev.sh sim    install, build, run the simulated robot on the CPU backend, print accuracy
#   ./.ci/dev.sh test   install, build, run the whole test suite
# Both leave the tools in build/bin/.
set -euo pipefail
cd "$(dirname "$0")/.."
what="${1:-}"
case "$what" in
  sim|test) ;;
  *) echo "usage: $0 sim|test" >&2; exit 2 ;;
esac
./.ci/install_deps.sh
jobs="$(nproc)"
cmake --preset default
cmake --build --preset default -j "$jobs"
if [ "$what" = sim ]; then
  exec ./build/bin/poleslam sim --particles 1000 --mode fastslam1 --seed 1
fi
ctest --preset default -j "$jobs"
