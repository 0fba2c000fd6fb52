/* Copies a meshed Gmsh model into an fdem_mesh: nodes (tags compacted to
 * 0..n-1), linear tetrahedra, and the physical groups of dimension 2 and 3. */
#include <gmshc.h>
#include <stdlib.h>
#include <string.h>

#include "gmsh_extract.h"

typedef struct {
  int64_t *index; /* node tag -> node index, -1 if unused */
  size_t max_tag;
} tag_map;

static fdem_status read_nodes(fdem_mesh *out, tag_map *map, fdem_error *err)
{
  int ierr = 0;
  size_t *tags = NULL, ntags = 0, ncoord = 0, npar = 0;
  double *coord = NULL, *par = NULL;
  gmshModelMeshGetNodes(&tags, &ntags, &coord, &ncoord, &par, &npar, -1, -1, 0, 0, &ierr);
  gmshFree(par);
  if (ierr) {
    gmshFree(tags);
    gmshFree(coord);
    return gmsh_failure(err, "reading nodes");
  }
  map->max_tag = 0;
  for (size_t i = 0; i < ntags; i++)
    if (tags[i] > map->max_tag) map->max_tag = tags[i];
  map->index = malloc((map->max_tag + 1) * sizeof *map->index);
  out->xyz = malloc(3 * ntags * sizeof *out->xyz);
  if (!map->index || !out->xyz) {
    gmshFree(tags);
    gmshFree(coord);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory reading %zu nodes", ntags);
  }
  for (size_t i = 0; i <= map->max_tag; i++) map->index[i] = -1;
  for (size_t i = 0; i < ntags; i++) map->index[tags[i]] = (int64_t)i;
  memcpy(out->xyz, coord, 3 * ntags * sizeof *out->xyz);
  out->n_nodes = (int64_t)ntags;
  gmshFree(tags);
  gmshFree(coord);
  return FDEM_OK;
}

static int64_t map_tag(const tag_map *m, size_t tag) { return tag <= m->max_tag ? m->index[tag] : -1; }

/* Appends the elements of `type` (4: tet, 2: triangle) on entity `entity`. */
static fdem_status append_elements(int type, int entity, int64_t **conn, int64_t *count, int64_t *cap,
                                   int32_t **group, int32_t group_id, const tag_map *map, fdem_error *err)
{
  int ierr = 0;
  size_t *etags = NULL, ne = 0, *ntags = NULL, nn = 0;
  gmshModelMeshGetElementsByType(type, &etags, &ne, &ntags, &nn, entity, 0, 1, &ierr);
  gmshFree(etags);
  if (ierr) {
    gmshFree(ntags);
    return gmsh_failure(err, "reading elements");
  }
  int per = type == 4 ? 4 : 3;
  int64_t n = (int64_t)(nn / (size_t)per);
  if (*count + n > *cap) {
    int64_t c = 2 * (*cap + n);
    int64_t *p = realloc(*conn, (size_t)c * (size_t)per * sizeof *p);
    int32_t *q = p ? realloc(*group, (size_t)c * sizeof *q) : NULL;
    if (p) *conn = p;
    if (q) *group = q;
    if (!p || !q) {
      gmshFree(ntags);
      return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory reading elements");
    }
    *cap = c;
  }
  for (int64_t e = 0; e < n; e++) {
    for (int k = 0; k < per; k++) {
      int64_t id = map_tag(map, ntags[e * per + k]);
      if (id < 0) {
        gmshFree(ntags);
        return fdem_fail(err, FDEM_ERR_MESH, "element refers to unknown node tag %zu", ntags[e * per + k]);
      }
      (*conn)[(*count + e) * per + k] = id;
    }
    (*group)[*count + e] = group_id;
  }
  *count += n;
  gmshFree(ntags);
  return FDEM_OK;
}

fdem_status gmsh_extract_mesh(fdem_mesh *out, fdem_error *err)
{
  tag_map map = {0};
  int ierr = 0;
  fdem_status st = read_nodes(out, &map, err);
  int64_t tet_cap = 0, tri_cap = 0;
  int *groups = NULL;
  size_t ng = 0;

  /* Tetrahedra volume entity by volume entity, so each knows its volume group. */
  int *vents = NULL;
  size_t nvents = 0;
  if (st == FDEM_OK) {
    gmshModelGetEntities(&vents, &nvents, 3, &ierr);
    if (ierr) st = gmsh_failure(err, "listing volumes");
  }
  gmshModelGetPhysicalGroups(&groups, &ng, 3, &ierr);
  out->volume_names = calloc(ng / 2 + 1, FDEM_NAME_MAX);
  if (!out->volume_names && st == FDEM_OK) st = fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  for (size_t g = 0; st == FDEM_OK && g + 1 < ng; g += 2) {
    char *name = NULL;
    gmshModelGetPhysicalName(3, groups[g + 1], &name, &ierr);
    snprintf(out->volume_names[out->n_volumes++], FDEM_NAME_MAX, "%s", name && name[0] ? name : "unnamed");
    gmshFree(name);
  }
  for (size_t v = 0; st == FDEM_OK && v + 1 < nvents; v += 2) {
    int32_t vol_group = -1;
    for (size_t g = 0; g + 1 < ng && vol_group < 0; g += 2) {
      int *ents = NULL;
      size_t ne = 0;
      gmshModelGetEntitiesForPhysicalGroup(3, groups[g + 1], &ents, &ne, &ierr);
      for (size_t k = 0; k < ne; k++)
        if (ents[k] == vents[v + 1]) vol_group = (int32_t)(g / 2);
      gmshFree(ents);
    }
    st = append_elements(4, vents[v + 1], &out->tets, &out->n_tets, &tet_cap, &out->tet_volume, vol_group, &map, err);
  }
  gmshFree(vents);
  gmshFree(groups);
  groups = NULL;

  /* Triangles of every named surface group. */
  if (st == FDEM_OK) gmshModelGetPhysicalGroups(&groups, &ng, 2, &ierr);
  if (st == FDEM_OK) {
    out->surface_names = calloc(ng / 2 + 1, FDEM_NAME_MAX);
    if (!out->surface_names) st = fdem_fail(err, FDEM_ERR_NOMEM, "out of memory");
  }
  for (size_t g = 0; st == FDEM_OK && g + 1 < ng; g += 2) {
    char *name = NULL;
    gmshModelGetPhysicalName(2, groups[g + 1], &name, &ierr);
    int32_t sid = out->n_surfaces++;
    snprintf(out->surface_names[sid], FDEM_NAME_MAX, "%s", name && name[0] ? name : "unnamed");
    gmshFree(name);
    int *ents = NULL;
    size_t ne = 0;
    gmshModelGetEntitiesForPhysicalGroup(2, groups[g + 1], &ents, &ne, &ierr);
    for (size_t k = 0; st == FDEM_OK && k < ne; k++)
      st = append_elements(2, ents[k], &out->tris, &out->n_tris, &tri_cap, &out->tri_surface, sid, &map, err);
    gmshFree(ents);
  }
  gmshFree(groups);
  free(map.index);
  if (st == FDEM_OK && out->n_tets == 0) st = fdem_fail(err, FDEM_ERR_MESH, "the mesh has no tetrahedra");
  return st;
}
