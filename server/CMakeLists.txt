# fdemd: the job service over libfdem (HTTP: libmicrohttpd, store: SQLite).
pkg_check_modules(MHD REQUIRED IMPORTED_TARGET libmicrohttpd)
pkg_check_modules(SQLITE REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(NETTLE REQUIRED IMPORTED_TARGET GLOBAL nettle) # SHA-256 of result files

add_executable(fdemd
  main.c
  config.c
  log.c
  store.c
  job_store.c
  series_store.c
  jobs.c
  job_worker.c
  job_process.c
  sha256.c
  text_buf.c
  http.c
  http_guard.c
  routes.c
  routes_jobs.c
  routes_results.c
  routes_model.c
  routes_stream.c
  routes_static.c)
target_link_libraries(fdemd PRIVATE fdem PkgConfig::MHD PkgConfig::SQLITE PkgConfig::NETTLE Threads::Threads)
# Where examples, the API documents and the dashboard are found unless
# --share-dir / FDEMD_SHARE_DIR say otherwise: the source tree for a build
# tree; deploy/install.sh passes the installed location.
set(FDEMD_SHARE_DIR "${CMAKE_SOURCE_DIR}" CACHE PATH "fdemd's default share folder")
target_compile_definitions(fdemd PRIVATE FDEMD_SHARE_DIR="${FDEMD_SHARE_DIR}")
# The launcher of jobs over MPI ranks (POST /api/v1/jobs?ranks=N): the one CMake found with the MPI.
if(FDEM_MPI AND MPIEXEC_EXECUTABLE)
  target_compile_definitions(fdemd PRIVATE FDEMD_MPIEXEC="${MPIEXEC_EXECUTABLE}")
else()
  target_compile_definitions(fdemd PRIVATE FDEMD_MPIEXEC="mpiexec")
endif()

# cmake --install (deploy/install.sh): the daemon and its share folder,
# PREFIX/share/fdemd, holding only what fdemd reads (server/routes_static.c):
# api/ (openapi.yaml, scene.schema.json, examples/), the dashboard's own files
# in web/, and of web/node_modules only the folders of its /vendor/ map.
# Point FDEMD_SHARE_DIR at the installed folder (deploy/install.sh passes
# -DFDEMD_SHARE_DIR=PREFIX/share/fdemd) or the installed fdemd reads the
# source tree by default.
install(TARGETS fdemd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(FDEMD_INSTALL_SHARE ${CMAKE_INSTALL_DATADIR}/fdemd)
install(FILES ${CMAKE_SOURCE_DIR}/api/openapi.yaml ${CMAKE_SOURCE_DIR}/api/scene.schema.json
        DESTINATION ${FDEMD_INSTALL_SHARE}/api)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/api/examples/ DESTINATION ${FDEMD_INSTALL_SHARE}/api/examples
        FILES_MATCHING PATTERN "*.json")
install(FILES ${CMAKE_SOURCE_DIR}/web/index.html ${CMAKE_SOURCE_DIR}/web/dashboard.css
        DESTINATION ${FDEMD_INSTALL_SHARE}/web)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/web/js/ DESTINATION ${FDEMD_INSTALL_SHARE}/web/js)
# From npm (deploy/install-deps.sh runs npm ci in web/): OPTIONAL so that the
# API installs without them; deploy/install.sh insists on them (the dashboard
# needs them).
foreach(vendor uplot/dist three/build three/examples/jsm)
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/web/node_modules/${vendor}/
          DESTINATION ${FDEMD_INSTALL_SHARE}/web/node_modules/${vendor} OPTIONAL)
endforeach()
