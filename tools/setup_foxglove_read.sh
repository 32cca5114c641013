#!/usr/bin/env bash
# Idempotent install of tools/foxglove_read (the Foxglove-library MCAP reader the bag tests use):
# `npm ci` from the committed package-lock.json, skipped when node_modules was installed from
# the same lock file (node_modules/.lock-hash holds its hash). Works offline once npm's cache
# holds the locked packages.
set -euo pipefail
cd "$(dirname "$0")/foxglove_read"

say() { printf '[setup] %s\n' "$*"; }
die() { printf '[setup] ERROR: %s\n' "$*" >&2; exit 1; }

# Debian 12's own nodejs package is 18: Node.js >= 20 comes from NodeSource.
NODESOURCE="Node.js >= 20 from NodeSource: curl -fsSL https://deb.nodesource.com/setup_20.x | bash - && apt-get install -y nodejs (Debian 12's own nodejs is 18, too old)"
command -v node >/dev/null 2>&1 || die "'node' (Node.js >= 20, with npm) is required for tools/foxglove_read. Install $NODESOURCE"
command -v npm >/dev/null 2>&1 || die "'npm' is required for tools/foxglove_read (NodeSource's nodejs includes it). Install $NODESOURCE"
major=$(node -p 'process.versions.node.split(".")[0]')
[ "$major" -ge 20 ] || die "Node.js >= 20 is required for tools/foxglove_read (found $(node --version)). Install $NODESOURCE"
# --check-only: the checks above alone (tools/bootstrap.sh step 1, before any download)
[ "${1:-}" != "--check-only" ] || exit 0

h=$( (cat package-lock.json; node --version) | sha256sum | cut -c1-16)
if [ "$(cat node_modules/.lock-hash 2>/dev/null)" = "$h" ]; then
  exit 0
fi
say "installing tools/foxglove_read (npm ci from package-lock.json)"
npm ci --ignore-scripts --no-audit --no-fund --prefer-offline --loglevel=error >/dev/null \
  || die "npm ci in tools/foxglove_read failed (network, or npm's cache lacks the locked packages)"
echo "$h" > node_modules/.lock-hash
