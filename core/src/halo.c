/* The ghost-node exchange (fdem/halo.h). A rank computes every tet and crack
 * element with a node it owns (partition.c); the other nodes of those
 * elements are its ghosts, received from their owners. Each rank finds both
 * directions itself from the shared partition: what it receives (the
 * non-owned nodes of its elements) and what it sends (its nodes in elements
 * that another rank computes), as (peer, node) pairs sorted once. With the
 * block cut a rank also computes the elements of the blocks it sums. */
#include "fdem/halo.h"

#include <stdlib.h>
#include <string.h>

#ifdef FDEM_HAVE_MPI
#include <mpi.h>
#endif

static int cmp_u64(const void *a, const void *b)
{
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return (x > y) - (x < y);
}

#define PAIR(peer, node) ((uint64_t)(peer) << 40 | (uint64_t)(node))
#define PAIR_PEER(p) ((int)((p) >> 40))
#define PAIR_NODE(p) ((int64_t)((p) & ((1ULL << 40) - 1)))

/* The pairs one element adds for rank `me`: its ghosts if it is local here,
 * and for every other rank it is local on, the nodes of it that `me` owns.
 * It is local on the owners of its nodes, on `block` (the rank that sums
 * its block, with the block cut; -1: none) and on the `n_extra` ranks of
 * `extra`. `ranks` has room for every rank. */
static void element_pairs(const int64_t *nodes, int count, const int32_t *owner, int32_t block, const int32_t *extra,
                          int64_t n_extra, int me, int32_t *ranks, uint64_t *recv, int64_t *nr, uint64_t *send,
                          int64_t *ns)
{
  int n_ranks = 0, here = 0;
  if (block >= 0) ranks[n_ranks++] = block, here = block == me;
  for (int64_t k = 0; k < count + n_extra; k++) {
    int32_t r = k < count ? owner[nodes[k]] : extra[k - count], seen = 0;
    for (int j = 0; j < n_ranks; j++) seen |= ranks[j] == r;
    if (!seen) ranks[n_ranks++] = r;
    here |= r == me;
  }
  if (n_ranks == 1) return; /* all its nodes on one rank: nothing crosses */
  for (int k = 0; k < count; k++) {
    int32_t s = owner[nodes[k]];
    if (here && s != me) recv[(*nr)++] = PAIR(s, nodes[k]);
    if (s == me)
      for (int j = 0; j < n_ranks; j++)
        if (ranks[j] != me) send[(*ns)++] = PAIR(ranks[j], nodes[k]);
  }
}

static int64_t sort_unique(uint64_t *v, int64_t n)
{
  qsort(v, (size_t)n, sizeof *v, cmp_u64);
  int64_t u = 0;
  for (int64_t i = 0; i < n; i++)
    if (i == 0 || v[i] != v[i - 1]) v[u++] = v[i];
  return u;
}

/* Counts the distinct peers of sorted pairs, into a rank-indexed mark. */
static void mark_peers(const uint64_t *v, int64_t n, uint8_t *is_peer)
{
  for (int64_t i = 0; i < n; i++) is_peer[PAIR_PEER(v[i])] = 1;
}

/* Each (peer, node) pair becomes one per copy of the node's mesh node (all
 * owned by the same rank, as adaptive insertion's cut keeps them). */
static uint64_t *pairs_by_mesh_node(const fdem_model *m, uint64_t *v, int64_t *n, fdem_error *err)
{
  int64_t nv = 0;
  for (int64_t i = 0; i < m->n_nodes; i++) nv = m->node_origin[i] + 1 > nv ? m->node_origin[i] + 1 : nv;
  int64_t *start = calloc((size_t)nv + 2, sizeof *start), *copy = malloc((size_t)(m->n_nodes + 1) * sizeof *copy);
  int64_t total = 0;
  uint64_t *out = NULL;
  if (!start || !copy) goto done;
  for (int64_t i = 0; i < m->n_nodes; i++) start[m->node_origin[i] + 2]++;
  for (int64_t k = 0; k < nv; k++) start[k + 2] += start[k + 1];
  for (int64_t i = 0; i < m->n_nodes; i++) copy[start[m->node_origin[i] + 1]++] = i; /* increasing within each */
  for (int64_t i = 0; i < *n; i++) {
    int64_t k = m->node_origin[PAIR_NODE(v[i])];
    total += start[k + 1] - start[k];
  }
  out = malloc((size_t)(total + 1) * sizeof *out);
  if (!out) goto done;
  total = 0;
  for (int64_t i = 0; i < *n; i++) {
    int64_t k = m->node_origin[PAIR_NODE(v[i])];
    for (int64_t j = start[k]; j < start[k + 1]; j++) out[total++] = PAIR(PAIR_PEER(v[i]), copy[j]);
  }
  *n = sort_unique(out, total);
done:
  free(start), free(copy), free(v);
  if (!out) fdem_fail(err, FDEM_ERR_NOMEM, "out of memory building the halo");
  return out;
}

fdem_status fdem_halo_build(const fdem_model *m, const fdem_partition *p, int rank, int max_fields, fdem_halo *h,
                            fdem_error *err)
{
  return fdem_halo_build_extra(m, p, rank, max_fields, NULL, h, err);
}

fdem_status fdem_halo_build_extra(const fdem_model *m, const fdem_partition *p, int rank, int max_fields,
                                  const fdem_halo_extra *extra, fdem_halo *h, fdem_error *err)
{
  memset(h, 0, sizeof *h);
  if (rank < 0 || rank >= p->parts)
    return fdem_fail(err, FDEM_ERR_LIMIT, "halo: rank %d of a %d-part partition", rank, p->parts);
  if (max_fields < 1) return fdem_fail(err, FDEM_ERR_INTERNAL, "halo: max_fields must be at least 1");
  if (m->n_nodes >= (int64_t)1 << 40) return fdem_fail(err, FDEM_ERR_LIMIT, "halo: more than 2^40 nodes");
  h->rank = rank;
  h->max_fields = max_fields;
  /* An element adds at most count ghost pairs and count x (ranks - 1) sends. */
  const int64_t n_extra = extra ? extra->tet_start[m->n_tets] : 0;
  int64_t cap = 4 * 5 * m->n_tets + 4 * 2 * n_extra + 6 * 7 * m->n_cracks + 1, nr = 0, ns = 0;
  uint64_t *recv = malloc((size_t)cap * sizeof *recv), *send = malloc((size_t)cap * sizeof *send);
  uint8_t *is_peer = calloc((size_t)p->parts, 1);
  int32_t *ranks = malloc((size_t)(p->parts + 8) * sizeof *ranks);
  if (!recv || !send || !is_peer || !ranks) {
    free(recv), free(send), free(is_peer), free(ranks);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory building the halo");
  }
  const int blocks = p->method == FDEM_PARTITION_BLOCKS || p->method == FDEM_PARTITION_METIS_BLOCKS;
  for (int64_t t = 0; t < m->n_tets; t++) {
    const int64_t e0 = extra ? extra->tet_start[t] : 0, e1 = extra ? extra->tet_start[t + 1] : 0;
    element_pairs(&m->tet[4 * t], 4, p->node_part, blocks ? p->tet_part[t] : -1, extra ? extra->tet_rank + e0 : NULL,
                  e1 - e0, rank, ranks, recv, &nr, send, &ns);
  }
  for (int64_t c = 0; c < m->n_cracks; c++)
    element_pairs(&m->cracks[c].node[0][0], 6, p->node_part, blocks ? p->crack_part[c] : -1, NULL, 0, rank, ranks,
                  recv, &nr, send, &ns);
  free(ranks);
  nr = sort_unique(recv, nr);
  ns = sort_unique(send, ns);
  if (extra && extra->by_mesh_node) {
    recv = pairs_by_mesh_node(m, recv, &nr, err);
    send = recv ? pairs_by_mesh_node(m, send, &ns, err) : (free(send), NULL);
    if (!recv || !send) {
      free(recv), free(send), free(is_peer);
      return err->status;
    }
  }
  mark_peers(recv, nr, is_peer);
  mark_peers(send, ns, is_peer);
  for (int r = 0; r < p->parts; r++) h->n_peers += is_peer[r];
  h->n_send = ns, h->n_recv = nr;
  h->peer = calloc((size_t)h->n_peers + 1, sizeof *h->peer);
  h->index = malloc((size_t)(ns + nr + 1) * sizeof *h->index);
  h->send_buf = malloc((size_t)(ns * max_fields + 1) * sizeof *h->send_buf);
  h->recv_buf = malloc((size_t)(nr * max_fields + 1) * sizeof *h->recv_buf);
#ifdef FDEM_HAVE_MPI
  h->requests = malloc((size_t)(2 * h->n_peers + 1) * sizeof(MPI_Request));
#endif
  if (!h->peer || !h->index || !h->send_buf || !h->recv_buf) {
    free(recv), free(send), free(is_peer);
    fdem_halo_free(h);
    return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory building the halo");
  }
  int k = 0;
  int64_t is = 0, ir = 0;
  for (int r = 0; r < p->parts; r++) {
    if (!is_peer[r]) continue;
    fdem_halo_peer *q = &h->peer[k++];
    q->rank = r;
    q->send = h->index + is;
    while (is < ns && PAIR_PEER(send[is]) == r) h->index[is] = PAIR_NODE(send[is]), is++;
    q->n_send = h->index + is - q->send;
    q->recv = h->index + ns + ir;
    while (ir < nr && PAIR_PEER(recv[ir]) == r) h->index[ns + ir] = PAIR_NODE(recv[ir]), ir++;
    q->n_recv = h->index + ns + ir - q->recv;
  }
  free(recv), free(send), free(is_peer);
  return FDEM_OK;
}

void fdem_halo_free(fdem_halo *h)
{
  free(h->peer), free(h->index), free(h->send_buf), free(h->recv_buf), free(h->requests);
  memset(h, 0, sizeof *h);
}

fdem_status fdem_halo_begin(fdem_halo *h, double *const *fields, int n_fields, fdem_error *err)
{
  if (h->open) return fdem_fail(err, FDEM_ERR_INTERNAL, "halo: an exchange is already open");
  if (n_fields < 1 || n_fields > h->max_fields)
    return fdem_fail(err, FDEM_ERR_INTERNAL, "halo: %d fields, built for 1 to %d", n_fields, h->max_fields);
  if (h->n_peers == 0) {
    h->open = n_fields;
    return FDEM_OK;
  }
#ifdef FDEM_HAVE_MPI
  MPI_Request *rq = h->requests;
  MPI_Comm comm = MPI_COMM_WORLD;
  double *sb = h->send_buf, *rb = h->recv_buf;
  for (int k = 0; k < h->n_peers; k++) {
    const fdem_halo_peer *q = &h->peer[k];
    if (MPI_Irecv(rb, (int)(q->n_recv * n_fields), MPI_DOUBLE, q->rank, 0, comm, &rq[k]) != MPI_SUCCESS)
      return fdem_fail(err, FDEM_ERR_IO, "halo: receive from rank %d failed", q->rank);
    rb += q->n_recv * n_fields;
  }
  for (int k = 0; k < h->n_peers; k++) {
    const fdem_halo_peer *q = &h->peer[k];
    for (int f = 0; f < n_fields; f++)
      for (int64_t i = 0; i < q->n_send; i++) sb[f * q->n_send + i] = fields[f][q->send[i]];
    if (MPI_Isend(sb, (int)(q->n_send * n_fields), MPI_DOUBLE, q->rank, 0, comm, &rq[h->n_peers + k]) != MPI_SUCCESS)
      return fdem_fail(err, FDEM_ERR_IO, "halo: send to rank %d failed", q->rank);
    sb += q->n_send * n_fields;
  }
  h->open = n_fields;
  return FDEM_OK;
#else
  (void)fields;
  return fdem_fail(err, FDEM_ERR_INTERNAL, "halo: %d peers in a build without MPI", h->n_peers);
#endif
}

fdem_status fdem_halo_end(fdem_halo *h, double *const *fields, fdem_error *err)
{
  int n_fields = h->open;
  if (!n_fields) return fdem_fail(err, FDEM_ERR_INTERNAL, "halo: no exchange is open");
  h->open = 0;
  if (h->n_peers == 0) return FDEM_OK;
#ifdef FDEM_HAVE_MPI
  if (MPI_Waitall(2 * h->n_peers, h->requests, MPI_STATUSES_IGNORE) != MPI_SUCCESS)
    return fdem_fail(err, FDEM_ERR_IO, "halo: the exchange failed");
  const double *rb = h->recv_buf;
  for (int k = 0; k < h->n_peers; k++) {
    const fdem_halo_peer *q = &h->peer[k];
    for (int f = 0; f < n_fields; f++)
      for (int64_t i = 0; i < q->n_recv; i++) fields[f][q->recv[i]] = rb[f * q->n_recv + i];
    rb += q->n_recv * n_fields;
  }
  return FDEM_OK;
#else
  (void)fields;
  return fdem_fail(err, FDEM_ERR_INTERNAL, "halo: %d peers in a build without MPI", h->n_peers);
#endif
}
