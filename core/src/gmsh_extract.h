/* Shared Gmsh plumbing (internal). Every use of the Gmsh API happens between
 * gmsh_session_begin() and gmsh_session_end(), which hold the Gmsh lock. */
#ifndef FDEM_GMSH_EXTRACT_H
#define FDEM_GMSH_EXTRACT_H

#include "fdem/mesh.h"

/* begin returns the caller's OpenMP thread count; pass it to end. */
int gmsh_session_begin(void);
void gmsh_session_end(int caller_threads);
fdem_status gmsh_failure(fdem_error *err, const char *what);

/* Copies the current Gmsh model's tetrahedra, nodes and physical groups. */
fdem_status gmsh_extract_mesh(fdem_mesh *out, fdem_error *err);

#endif
