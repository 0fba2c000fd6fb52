/* The wetted volume as the volume of a closed surface, and its gradient.
 *
 * The fluid touches the cavity faces and both faces of every wet crack
 * element. In the breakable region every tetrahedron has its own nodes, so
 * these triangles do not close: where a crack element at the wall opens a
 * little (elastically, or a dry one beside a wet one), a strip opens at its
 * mouth, and the sum of (x . n) a / 3 over an open surface depends on where
 * the origin is.
 *
 * The surface is closed through representative points: each mesh node
 * touched by the fluid has one, the mean of its model-node copies on the
 * surface. For every surface triangle (a, b, c), with representatives
 * (A, B, C), the polyhedron made of the triangle, the reversed triangle
 * (A, C, B) and the three quadrilaterals joining each edge to its
 * representative edge is closed; so is the surface S* of the cavity's
 * representative triangles. Their volumes add up to the volume enclosed by
 * the surface triangles and the quadrilaterals ("fins"), which bridge every
 * gap between copies of a node: the representative triangles cancel
 * (S* against the cavity's caps, a wet crack's two caps against each
 * other), and the fins of two faces that share copies cancel too (each
 * quadrilateral is split along the diagonal fixed by the mesh node ids).
 * Each closed polyhedron is summed about one of its own points, so the
 * result does not depend on the origin or the orientation of the frame and
 * keeps its digits far from the origin.
 *
 * The same pass gives dV/dx for every node: the fluid's force on it is
 * P dV/dx, exactly the force whose work is P dV, and K / V (dV/dx)^2 / m
 * bounds the frequency the fluid adds (its stiffness is K / V g g^T).
 *
 * The pieces (each cavity face's cap and polyhedron, each wet element's
 * two polyhedra) are computed in parallel, a chunk at a time, each into its
 * own record of terms; the records are then added up on one thread in the
 * pieces' order, term by term, as one thread computing them would: the
 * same bits for any thread count, and the serial part is the additions
 * alone (after breakdown the surface had become 8% of a thread's step on
 * the seed case, the other thread waiting).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sim_internal.h"

/* One piece's contribution: its volume and its gradient terms, in the
 * order one thread would add them (a polyhedron has 8 triangles). */
enum { PIECE_TERMS = 24, PIECE_CHUNK = 1024 };
typedef struct surface_piece {
  double volume;
  int n;
  double *g[PIECE_TERMS];
  double d[PIECE_TERMS][3];
} surface_piece;

fdem_status fluid_surface_init(fdem_sim *s, fdem_error *err)
{
  fluid_state *f = &s->fluid;
  const fdem_model *m = s->model;
  int64_t n_mesh = 0;
  for (int64_t n = 0; n < s->n_nodes; n++)
    if (m->node_origin[n] + 1 > n_mesh) n_mesh = m->node_origin[n] + 1;
  size_t nn = (size_t)s->n_nodes + 1, nm = (size_t)n_mesh + 1;
  f->node_slot = malloc(nn * sizeof *f->node_slot);
  f->slot_node = malloc(nn * sizeof *f->slot_node);
  f->slot_rep = malloc(nn * sizeof *f->slot_rep);
  f->slot_grad = malloc(3 * nn * sizeof *f->slot_grad);
  f->mesh_rep = malloc(nm * sizeof *f->mesh_rep);
  f->rep_count = calloc(nm, sizeof *f->rep_count);
  f->rep_pos = malloc(3 * nm * sizeof *f->rep_pos);
  f->rep_grad = malloc(3 * nm * sizeof *f->rep_grad);
  if (!f->node_slot || !f->slot_node || !f->slot_rep || !f->slot_grad || !f->mesh_rep || !f->rep_count ||
      !f->rep_pos || !f->rep_grad)
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory (wetted surface)");
  f->pieces = malloc(PIECE_CHUNK * sizeof *f->pieces);
  if (!f->pieces) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory (wetted surface)");
  memset(f->node_slot, 0xff, nn * sizeof *f->node_slot); /* -1 */
  memset(f->mesh_rep, 0xff, nm * sizeof *f->mesh_rep);
  f->n_slots = f->n_reps = 0;
  for (int64_t i = 0; i < f->n_cavity_faces; i++) fluid_surface_add_nodes(s, m->faces[f->cavity_face[i]].node);
  return FDEM_OK;
}

void fluid_surface_free(fluid_state *f)
{
  free(f->node_slot);
  free(f->slot_node);
  free(f->slot_rep);
  free(f->slot_grad);
  free(f->mesh_rep);
  free(f->rep_count);
  free(f->rep_pos);
  free(f->rep_grad);
  free(f->cavity_face);
  free(f->pieces);
}

/* Puts the nodes of one surface triangle on the surface (one thread, in
 * the order faces join: the cavity's, then wet crack elements' as they get
 * wet, which a resumed run replays). */
void fluid_surface_add_nodes(fdem_sim *s, const int64_t nd[3])
{
  fluid_state *f = &s->fluid;
  for (int k = 0; k < 3; k++) {
    int64_t n = nd[k];
    if (f->node_slot[n] >= 0) continue;
    int64_t o = s->model->node_origin[n];
    if (f->mesh_rep[o] < 0) f->mesh_rep[o] = (int32_t)f->n_reps++;
    int32_t r = f->mesh_rep[o];
    f->rep_count[r]++;
    f->node_slot[n] = (int32_t)f->n_slots;
    f->slot_node[f->n_slots] = n;
    f->slot_rep[f->n_slots++] = r;
    boundary_mark_loaded(s, n);
  }
}

/* A point of a polyhedron relative to its reference, and where its share of
 * the gradient goes. */
typedef struct {
  double p[3];
  double *g;
} vertex;

/* Records triangle (a, b, c)'s gradient terms and returns its term of the
 * divergence theorem, det(a, b, c) / 6. */
static double triangle(surface_piece *pc, const vertex *a, const vertex *b, const vertex *c)
{
  const double *p = a->p, *q = b->p, *r = c->p;
  double qr[3] = {q[1] * r[2] - q[2] * r[1], q[2] * r[0] - q[0] * r[2], q[0] * r[1] - q[1] * r[0]};
  double rp[3] = {r[1] * p[2] - r[2] * p[1], r[2] * p[0] - r[0] * p[2], r[0] * p[1] - r[1] * p[0]};
  double pq[3] = {p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]};
  const vertex *v[3] = {a, b, c};
  const double *t[3] = {qr, rp, pq};
  for (int k = 0; k < 3; k++, pc->n++) {
    pc->g[pc->n] = v[k]->g;
    for (int d = 0; d < 3; d++) pc->d[pc->n][d] = t[k][d] / 6;
  }
  return (p[0] * qr[0] + p[1] * qr[1] + p[2] * qr[2]) / 6;
}

/* The closed polyhedron of surface triangle nd (fluid-outward): the
 * triangle, its representative triangle reversed, and the three fins, about
 * the first representative point. */
static double prism(surface_piece *pc, const fluid_state *f, const fdem_sim *s, const int64_t nd[3])
{
  vertex v[3], r[3];
  const double *ref = &f->rep_pos[3 * f->slot_rep[f->node_slot[nd[0]]]];
  for (int k = 0; k < 3; k++) {
    int32_t slot = f->node_slot[nd[k]], rep = f->slot_rep[slot];
    v[k] = (vertex){{s->x[nd[k]] - ref[0], s->y[nd[k]] - ref[1], s->z[nd[k]] - ref[2]}, &f->slot_grad[3 * slot]};
    const double *rp = &f->rep_pos[3 * rep];
    r[k] = (vertex){{rp[0] - ref[0], rp[1] - ref[1], rp[2] - ref[2]}, &f->rep_grad[3 * rep]};
  }
  double a = triangle(pc, &v[0], &v[1], &v[2]), b = triangle(pc, &r[0], &r[2], &r[1]), vol = a + b;
  for (int k = 0; k < 3; k++) {
    int i = k, j = (k + 1) % 3; /* edge i -> j; its fin is (j, i, I, J) */
    if (s->model->node_origin[nd[i]] < s->model->node_origin[nd[j]])
      a = triangle(pc, &v[j], &v[i], &r[j]), b = triangle(pc, &v[i], &r[i], &r[j]);
    else
      a = triangle(pc, &v[j], &v[i], &r[i]), b = triangle(pc, &v[j], &r[i], &r[j]);
    vol += a + b;
  }
  return vol;
}

/* The representative triangle of cavity face nd (fluid-outward) about ref. */
static double cap(surface_piece *pc, const fluid_state *f, const int64_t nd[3], const double ref[3])
{
  vertex r[3];
  for (int k = 0; k < 3; k++) {
    int32_t rep = f->slot_rep[f->node_slot[nd[k]]];
    const double *rp = &f->rep_pos[3 * rep];
    r[k] = (vertex){{rp[0] - ref[0], rp[1] - ref[1], rp[2] - ref[2]}, &f->rep_grad[3 * rep]};
  }
  return triangle(pc, &r[0], &r[1], &r[2]);
}

/* Piece i: 2 per cavity face (its cap, then its polyhedron), then 2 per wet
 * element (side 0's polyhedron, then side 1's). */
static void compute_piece(const fluid_state *f, const fdem_sim *s, int64_t i, const double ref[3], surface_piece *pc)
{
  const fdem_model *m = s->model;
  pc->n = 0;
  if (i < 2 * f->n_cavity_faces) {
    const int64_t *nd = m->faces[f->cavity_face[i / 2]].node; /* outward from the rock: into the fluid */
    const int64_t out[3] = {nd[0], nd[2], nd[1]};
    pc->volume = i % 2 == 0 ? cap(pc, f, out, ref) : prism(pc, f, s, out);
    return;
  }
  const fdem_crack_element *ce = &m->cracks[f->wet_list[(i - 2 * f->n_cavity_faces) / 2]];
  /* Both faces' vertex order gives the normal from side 0 to side 1: out
   * of the fluid for side 1, into it for side 0. */
  const int64_t side0[3] = {ce->node[0][0], ce->node[0][2], ce->node[0][1]};
  pc->volume = i % 2 == 0 ? prism(pc, f, s, side0) : prism(pc, f, s, ce->node[1]);
}

double fluid_surface_volume(fdem_sim *s)
{
  fluid_state *f = &s->fluid;
  memset(f->rep_pos, 0, (size_t)(3 * f->n_reps) * sizeof(double));
  memset(f->rep_grad, 0, (size_t)(3 * f->n_reps) * sizeof(double));
  memset(f->slot_grad, 0, (size_t)(3 * f->n_slots) * sizeof(double));
  for (int64_t i = 0; i < f->n_slots; i++) {
    int64_t n = f->slot_node[i];
    double *rp = &f->rep_pos[3 * f->slot_rep[i]];
    rp[0] += s->x[n], rp[1] += s->y[n], rp[2] += s->z[n];
  }
  for (int64_t r = 0; r < f->n_reps; r++)
    for (int d = 0; d < 3; d++) f->rep_pos[3 * r + d] /= f->rep_count[r];
  double v = 0;
  const double ref[3] = {f->rep_pos[0], f->rep_pos[1], f->rep_pos[2]};
  const int64_t n_pieces = 2 * (f->n_cavity_faces + f->n_wet);
  for (int64_t i0 = 0; i0 < n_pieces; i0 += PIECE_CHUNK) {
    const int64_t n = n_pieces - i0 < PIECE_CHUNK ? n_pieces - i0 : PIECE_CHUNK; /* even: a face's pieces stay together */
#pragma omp parallel for schedule(static) if (n > 64)
    for (int64_t k = 0; k < n; k++) compute_piece(f, s, i0 + k, ref, &f->pieces[k]);
    for (int64_t k = 0; k < n; k += 2) {
      for (int h = 0; h < 2; h++) {
        const surface_piece *pc = &f->pieces[k + h];
        for (int t = 0; t < pc->n; t++) pc->g[t][0] += pc->d[t][0], pc->g[t][1] += pc->d[t][1], pc->g[t][2] += pc->d[t][2];
      }
      v += f->pieces[k].volume + f->pieces[k + 1].volume;
    }
  }
  /* A node's gradient: its own plus its share of its representative's. */
#pragma omp parallel for schedule(static) if (f->n_slots > 4096)
  for (int64_t i = 0; i < f->n_slots; i++) {
    int32_t r = f->slot_rep[i];
    for (int d = 0; d < 3; d++) f->slot_grad[3 * i + d] += f->rep_grad[3 * r + d] / f->rep_count[r];
  }
  return v;
}
