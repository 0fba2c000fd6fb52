# fdemd in a container, on Debian 12.
#
# NOT built or run by the test suite: the CI machine has no container engine.
# From the top of the source tree:
#   docker build -f deploy/Dockerfile -t fdemd .
#   docker run -d --name fdemd -p 127.0.0.1:8080:8080 -v fdemd-data:/var/lib/fdemd \
#              -e FDEMD_TOKEN="$(openssl rand -hex 16)" fdemd
#   docker logs -f fdemd                       # fdemd's log lines
#   docker stop fdemd                          # SIGTERM: running jobs checkpoint, resume on the next start
# Inside the container fdemd listens on 0.0.0.0:8080, which it allows only with
# a token (docs/service.md): give FDEMD_TOKEN, or deploy/docker-entrypoint.sh
# makes one and keeps it in the volume (docker exec fdemd cat /var/lib/fdemd/token).
# The other FDEMD_* variables (deploy/fdemd.env.example) work with -e or --env-file.
# The data (database and job folders) is the volume /var/lib/fdemd; a bind
# mount must be writable by the image's user fdemd (docker run --user to change it).

# ---- build: the packages of deploy/install-deps.sh (it is what runs here) ----
FROM debian:12 AS build
WORKDIR /src
COPY deploy/install-deps.sh deploy/
COPY web/package.json web/package-lock.json web/
RUN ./deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
# deploy/Dockerfile.dockerignore keeps build trees and node_modules out.
COPY . .
# FDEM_NATIVE=OFF: a binary for any x86-64 CPU, not only the one it was built on.
RUN FDEM_NATIVE=OFF FDEM_INSTALL_BUILD_DIR=/tmp/build ./deploy/install.sh --no-deps /opt/fdem

# ---- run: the libraries fdem and fdemd link, curl for the health check ----
FROM debian:12
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      libgmsh4.8 libhdf5-103-1 libmicrohttpd12 libcjson1 libsqlite3-0 libnettle8 libmetis5 libopenmpi3 openmpi-bin libgomp1 curl ca-certificates \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --user-group --home-dir /var/lib/fdemd --no-create-home --shell /usr/sbin/nologin fdemd \
 && install -d -o fdemd -g fdemd -m 700 /var/lib/fdemd
COPY --from=build /opt/fdem /opt/fdem
COPY deploy/docker-entrypoint.sh /usr/local/bin/fdemd-entrypoint
ENV PATH=/opt/fdem/bin:$PATH \
    HOME=/var/lib/fdemd \
    FDEMD_LISTEN=0.0.0.0:8080 \
    FDEMD_DATA_DIR=/var/lib/fdemd
USER fdemd
WORKDIR /var/lib/fdemd
VOLUME /var/lib/fdemd
EXPOSE 8080
STOPSIGNAL SIGTERM
# (with another FDEMD_LISTEN port, change the port here too)
HEALTHCHECK --interval=30s --timeout=5s --start-period=15s --retries=3 \
  CMD curl -fsS http://127.0.0.1:8080/api/v1/health || exit 1
ENTRYPOINT ["/usr/local/bin/fdemd-entrypoint"]
# Further fdemd options, e.g.: docker run ... fdemd --queue-max 16 --verbose
CMD []
