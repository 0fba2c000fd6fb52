# fdemd: the job service over libfdem (HTTP: libmicrohttpd, store: SQLite).
pkg_check_modules(MHD REQUIRED IMPORTED_TARGET libmicrohttpd)
pkg_check_modules(SQLITE REQUIRED IMPORTED_TARGET sqlite3)

add_executable(fdemd
  main.c
  config.c
  log.c
  store.c
  job_store.c
  series_store.c
  jobs.c
  job_worker.c
  sha256.c
  http.c
  routes.c
  routes_jobs.c
  routes_results.c
  routes_model.c
  routes_stream.c
  routes_static.c)
target_link_libraries(fdemd PRIVATE fdem PkgConfig::MHD PkgConfig::SQLITE Threads::Threads)
# Where examples, the API documents and the dashboard are found unless
# --share-dir / FDEMD_SHARE_DIR say otherwise: the source tree for a build
# tree; deploy/install.sh passes the installed location.
set(FDEMD_SHARE_DIR "${CMAKE_SOURCE_DIR}" CACHE PATH "fdemd's default share folder")
target_compile_definitions(fdemd PRIVATE FDEMD_SHARE_DIR="${FDEMD_SHARE_DIR}")
