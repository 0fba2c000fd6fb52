#!/usr/bin/env bash
# Installs every Debian 12 package fdem needs to build, run and test.
# Idempotent: when everything is present it only runs dpkg-query and exits.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config git
  libgmsh-dev            # geometry + meshing (C API, gmshc.h)
  libhdf5-dev hdf5-tools # results files; h5dump is used by tests
  libmicrohttpd-dev      # fdemd HTTP server
  libcjson-dev           # JSON (scenes, API)
  libsqlite3-dev         # fdemd job store
  nettle-dev             # SHA-256 of result files
  libmetis-dev           # mesh partitioning for domain decomposition (fdem partition)
  libopenmpi-dev openmpi-bin # the domain decomposition's ranks (MPI; tests run them oversubscribed)
  libomp-14-dev clang    # clang builds (fuzzer, TSan) use LLVM's OpenMP
  curl python3 python3-yaml python3-jsonschema # integration tests drive the daemon (and check its answers against api/openapi.yaml)
  chromium               # the dashboard's browser tests (driven by playwright-core from npm)
)

missing=()
# Node.js and npm: the dashboard's libraries and its browser tests (web/).
# A Node.js from elsewhere (NodeSource) already carries npm.
command -v npm >/dev/null 2>&1 || PACKAGES+=(nodejs npm)
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

# The dashboard's npm packages (web/package-lock.json), into web/node_modules.
npm_packages() {
  local web; web="$(cd "$(dirname "$0")/../web" && pwd)"
  if [ -f "$web/node_modules/.package-lock.json" ] && [ "$web/node_modules/.package-lock.json" -nt "$web/package-lock.json" ]; then
    echo "install-deps: web/node_modules up to date"
    return 0
  fi
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error) ||
    { echo "install-deps: npm ci failed in web/ (no access to the npm registry?)" >&2; return 1; }
}

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  npm_packages
  exit $?
fi

echo "install-deps: missing: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    SUDO="sudo"
  else
    echo "install-deps: not root and no sudo; run as root: apt-get install ${missing[*]}" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq || { echo "install-deps: apt-get update failed (no network to Debian's mirrors?)" >&2; exit 1; }
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: installed ${#missing[@]} package(s)"
npm_packages
