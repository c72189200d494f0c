#!/usr/bin/env bash
# End-to-end test of `fvr view` in Debian's Chromium:  tests/e2e/run.sh FVR_BINARY
# Installs playwright-core (npm, no browser download) beside this script, then runs the test.
# Needs node, npm and /usr/bin/chromium (apt-get install -y nodejs npm chromium).
set -euo pipefail

if [ $# -ne 1 ]; then
  echo "usage: $0 FVR_BINARY" >&2
  exit 2
fi
if [ ! -x "$1" ]; then
  echo "run.sh: '$1' is not an executable file" >&2
  exit 2
fi
if [ ! -x /usr/bin/chromium ]; then
  echo "run.sh: /usr/bin/chromium is missing (apt-get install -y chromium)" >&2
  exit 2
fi
binary=$(realpath "$1")  # before the cd

cd "$(dirname "${BASH_SOURCE[0]}")"
npm install --no-audit --no-fund
exec node viewer.test.mjs "$binary"
