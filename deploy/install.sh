#!/usr/bin/env bash
# Builds fdem and fdemd and installs them under PREFIX (default /usr/local):
#   PREFIX/bin/fdem, PREFIX/bin/fdemd
#   PREFIX/share/fdemd/api/   openapi.yaml, scene.schema.json, examples/
#   PREFIX/share/fdemd/web/   the dashboard and the npm folders fdemd serves
# The installed fdemd finds that share folder by default (built with
# -DFDEMD_SHARE_DIR=PREFIX/share/fdemd), so it needs no --share-dir.
#
# usage: deploy/install.sh [--unit] [--no-deps] [PREFIX]
#   --unit     also install the systemd service (as root): the system user
#              fdemd, /etc/systemd/system/fdemd.service (deploy/fdemd.service
#              with PREFIX in its paths) and /etc/fdemd/fdemd.env (from
#              deploy/fdemd.env.example; an existing one is kept). It does not
#              start it: systemctl enable --now fdemd
#   --no-deps  skip deploy/install-deps.sh (packages and web/node_modules are there)
# Environment:
#   FDEM_INSTALL_BUILD_DIR  build tree (default build-install; build/ is left
#                           alone: its fdemd reads the source tree)
#   FDEM_NATIVE             ON (default): -march=native, for this machine;
#                           OFF: a binary for any x86-64 CPU (deploy/Dockerfile)
#   DESTDIR                 stage the files under DESTDIR (as cmake --install)
set -euo pipefail
cd "$(dirname "$0")/.."

unit=0 deps=1 prefix=/usr/local
for a in "$@"; do
  case $a in
    --unit) unit=1 ;;
    --no-deps) deps=0 ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    -*) echo "install: unknown option $a (see deploy/install.sh --help)" >&2; exit 1 ;;
    *) prefix=$a ;;
  esac
done
case $prefix in
  /*) prefix=${prefix%/} ;;
  *) echo "install: PREFIX must be an absolute path, not '$prefix'" >&2; exit 1 ;;
esac
dir=${FDEM_INSTALL_BUILD_DIR:-build-install}
destdir=${DESTDIR:-}
share=$prefix/share/fdemd
[ -n "$prefix" ] || prefix=/

[ "$deps" -eq 0 ] || ./deploy/install-deps.sh
for f in web/node_modules/uplot/dist/uPlot.iife.min.js web/node_modules/three/build/three.module.js \
         web/node_modules/three/examples/jsm/controls/OrbitControls.js; do
  [ -f "$f" ] || { echo "install: $f is missing: the dashboard needs its npm packages (deploy/install-deps.sh, or npm ci in web/)" >&2; exit 1; }
done

echo "install: building in $dir (fdem, fdemd; share folder $share)"
FDEM_BUILD_TARGET="fdem_cli fdemd" ./deploy/build.sh "$dir" -DCMAKE_INSTALL_PREFIX="$prefix" \
  -DFDEMD_SHARE_DIR="$share" -DFDEM_NATIVE="${FDEM_NATIVE:-ON}"
# build.sh's own failure check does not fire under pipefail (PIPESTATUS after
# "|| true"): build once more, up to date in a second when it worked, so a
# failed compile stops here instead of installing stale binaries.
cmake --build "$dir" -j "$(nproc 2>/dev/null || echo 2)" --target fdem_cli fdemd >"$dir/install-build.log" 2>&1 ||
  { tail -40 "$dir/install-build.log"; echo "install: compilation failed in $dir" >&2; exit 1; }

# Root only where needed: PREFIX (or its nearest existing parent) not writable.
SUDO=""
as_root() {
  if [ "$(id -u)" -eq 0 ]; then return 0; fi
  command -v sudo >/dev/null 2>&1 || { echo "install: $1 needs root and there is no sudo; run as root" >&2; exit 1; }
  SUDO=sudo
}
target=$destdir$prefix
while [ ! -e "$target" ]; do target=$(dirname "$target"); done
[ -w "$target" ] || as_root "writing $destdir$prefix"

$SUDO cmake --install "$dir" --prefix "$prefix" >"$dir/install.log" 2>&1 ||
  { cat "$dir/install.log"; echo "install: cmake --install failed" >&2; exit 1; }
for f in bin/fdem bin/fdemd share/fdemd/api/openapi.yaml share/fdemd/web/index.html; do
  [ -e "$destdir$prefix/$f" ] || { echo "install: $destdir$prefix/$f was not installed" >&2; exit 1; }
done
echo "install: $destdir$prefix/bin/fdem, $destdir$prefix/bin/fdemd, $destdir$share/"

if [ "$unit" -eq 1 ]; then
  as_root "installing the systemd unit"
  etc=$destdir/etc
  $SUDO install -d -m 755 "$etc/systemd/system"
  sed "/^#/!s|/usr/local|$prefix|g" deploy/fdemd.service | $SUDO tee "$etc/systemd/system/fdemd.service" >/dev/null
  $SUDO chmod 644 "$etc/systemd/system/fdemd.service"
  $SUDO install -d -m 755 "$etc/fdemd"
  if [ -e "$etc/fdemd/fdemd.env" ]; then
    echo "install: kept $etc/fdemd/fdemd.env"
  else # root-only: it may come to hold the token
    sed "s|/usr/local|$prefix|g" deploy/fdemd.env.example | $SUDO tee "$etc/fdemd/fdemd.env" >/dev/null
    $SUDO chmod 600 "$etc/fdemd/fdemd.env"
  fi
  if [ -z "$destdir" ]; then
    if ! id fdemd >/dev/null 2>&1; then
      $SUDO useradd --system --user-group --home-dir /var/lib/fdemd --no-create-home \
        --shell /usr/sbin/nologin --comment "fdem job service" fdemd
    fi
    if [ -d /run/systemd/system ]; then $SUDO systemctl daemon-reload; fi
  fi
  echo "install: $etc/systemd/system/fdemd.service, settings in $etc/fdemd/fdemd.env"
  echo "         start it: sudo systemctl enable --now fdemd; log: journalctl -u fdemd -f"
fi
