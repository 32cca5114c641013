#!/usr/bin/env bash
# Idempotent install of tools/foxglove_read (the Foxglove-library MCAP reader the bag tests use):
# `npm ci` from the committed package-lock.json, skipped when node_modules was installed from
# the same lock file (node_modules/.lock-hash holds its hash). Works offline once npm's cache
# holds the locked packages.
set -euo pipefail
cd "$(dirname "$0")/foxglove_read"

say() { printf '[setup] %s\n' "$*"; }
die() { printf '[setup] ERROR: %s\n' "$*" >&2; exit 1; }

command -v node >/dev/null 2>&1 || die "'node' (Node.js >= 20) is required for tools/foxglove_read. Install it: apt-get update && apt-get install -y nodejs npm"
command -v npm >/dev/null 2>&1 || die "'npm' is required for tools/foxglove_read. Install it: apt-get update && apt-get install -y npm"
major=$(node -p 'process.versions.node.split(".")[0]')
[ "$major" -ge 20 ] || die "Node.js >= 20 is required for tools/foxglove_read (found $(node --version)); install a newer nodejs"

h=$( (cat package-lock.json; node --version) | sha256sum | cut -c1-16)
if [ "$(cat node_modules/.lock-hash 2>/dev/null)" = "$h" ]; then
  exit 0
fi
say "installing tools/foxglove_read (npm ci from package-lock.json)"
npm ci --ignore-scripts --no-audit --no-fund --prefer-offline --loglevel=error >/dev/null \
  || die "npm ci in tools/foxglove_read failed (network, or npm's cache lacks the locked packages)"
echo "$h" > node_modules/.lock-hash
