#!/bin/sh
# deploy/Dockerfile's entrypoint: runs fdemd (FDEMD_LISTEN=0.0.0.0:8080 in the
# image). fdemd refuses an address other than loopback without a token, so
# when FDEMD_TOKEN is not given this makes one, once, and keeps it in the data
# volume, readable by the container's user only.
set -eu
data=${FDEMD_DATA_DIR:-/var/lib/fdemd}
if [ -z "${FDEMD_TOKEN:-}" ]; then
  file=$data/token
  if [ ! -s "$file" ]; then
    (umask 077 && head -c 16 /dev/urandom | od -An -tx1 | tr -d ' \n' >"$file")
    echo "fdemd-entrypoint: no FDEMD_TOKEN given: made one in $file (docker exec CONTAINER cat $file)" >&2
  fi
  FDEMD_TOKEN=$(cat "$file")
  export FDEMD_TOKEN
fi
exec fdemd "$@"
