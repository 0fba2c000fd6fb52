/* Mesh statistics: counts, sizes and the quality figures that govern the
 * stable time step (the smallest dihedral angle flags sliver tetrahedra). */
#include <math.h>
#include <stdio.h>

#include "fdem/mesh.h"

static void corner(const fdem_model *m, int64_t t, int k, double p[3])
{
  int64_t n = m->tet[4 * t + k];
  p[0] = m->x0[n], p[1] = m->y0[n], p[2] = m->z0[n];
}

static void face_normal(const double a[3], const double b[3], const double c[3], double n[3])
{
  double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  n[0] = u[1] * v[2] - u[2] * v[1];
  n[1] = u[2] * v[0] - u[0] * v[2];
  n[2] = u[0] * v[1] - u[1] * v[0];
  double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (int k = 0; k < 3; k++) n[k] /= l;
}

void fdem_model_stats(const fdem_model *m, const fdem_mesh *mesh, fdem_mesh_stats *st)
{
  *st = (fdem_mesh_stats){.nodes = m->n_nodes, .tets = m->n_tets, .crack_elements = m->n_cracks,
                          .boundary_faces = m->n_boundary_faces, .mesh_nodes = mesh ? mesh->n_nodes : 0,
                          .size_min = INFINITY, .min_dihedral_deg = 180, .mesh_seconds = mesh ? mesh->mesh_seconds : 0};
  int64_t brk = 0;
  double size_sum = 0;
  for (int64_t t = 0; t < m->n_tets; t++) {
    double p[4][3];
    for (int k = 0; k < 4; k++) corner(m, t, k, p[k]);
    double edge_sum = 0;
    for (int a = 0; a < 4; a++)
      for (int b = a + 1; b < 4; b++)
        edge_sum += sqrt((p[a][0] - p[b][0]) * (p[a][0] - p[b][0]) + (p[a][1] - p[b][1]) * (p[a][1] - p[b][1]) +
                         (p[a][2] - p[b][2]) * (p[a][2] - p[b][2]));
    double h = edge_sum / 6; /* element size: mean edge length */
    size_sum += h;
    if (h < st->size_min) st->size_min = h;
    if (h > st->size_max) st->size_max = h;
    double n[4][3];
    for (int f = 0; f < 4; f++)
      face_normal(p[fdem_tet_face_corners[f][0]], p[fdem_tet_face_corners[f][1]], p[fdem_tet_face_corners[f][2]], n[f]);
    for (int a = 0; a < 4; a++)
      for (int b = a + 1; b < 4; b++) {
        double c = -(n[a][0] * n[b][0] + n[a][1] * n[b][1] + n[a][2] * n[b][2]);
        double ang = acos(fmax(-1.0, fmin(1.0, c))) * 180 / M_PI;
        if (ang < st->min_dihedral_deg) st->min_dihedral_deg = ang;
        if (ang > st->max_dihedral_deg) st->max_dihedral_deg = ang;
      }
    double u[3], v[3], w[3];
    for (int k = 0; k < 3; k++) u[k] = p[1][k] - p[0][k], v[k] = p[2][k] - p[0][k], w[k] = p[3][k] - p[0][k];
    st->volume += (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) +
                   u[2] * (v[0] * w[1] - v[1] * w[0])) / 6;
    brk += m->tet_breakable[t];
  }
  st->size_mean = m->n_tets ? size_sum / (double)m->n_tets : 0;
  st->breakable_fraction = m->n_tets ? (double)brk / (double)m->n_tets : 0;
  if (m->n_tets == 0) st->size_min = 0;
}

void fdem_model_stats_write_json(const fdem_model *m, const fdem_mesh_stats *st, FILE *out)
{
  fprintf(out, "{\"nodes\": %lld, \"tets\": %lld, \"crack_elements\": %lld, \"mesh_nodes\": %lld, ",
          (long long)st->nodes, (long long)st->tets, (long long)st->crack_elements, (long long)st->mesh_nodes);
  fprintf(out, "\"boundary_faces\": %lld, \"surface_faces\": {", (long long)st->boundary_faces);
  for (int s = 0; s < m->n_surfaces; s++)
    fprintf(out, "%s\"%s\": %lld", s ? ", " : "", m->surface_names[s],
            (long long)(m->surface_offset[s + 1] - m->surface_offset[s]));
  fprintf(out, "}, \"volumes\": [");
  for (int v = 0; v < m->n_volumes; v++) fprintf(out, "%s\"%s\"", v ? ", " : "", m->volume_names[v]);
  fprintf(out,
          "], \"breakable_fraction\": %.6g, \"size_min\": %.6g, \"size_max\": %.6g, \"size_mean\": %.6g, "
          "\"min_dihedral_deg\": %.4g, \"max_dihedral_deg\": %.4g, \"volume\": %.9g, \"mesh_seconds\": %.3f, "
          "\"topology_seconds\": %.3f}",
          st->breakable_fraction, st->size_min, st->size_max, st->size_mean, st->min_dihedral_deg,
          st->max_dihedral_deg, st->volume, st->mesh_seconds, st->topology_seconds);
}
