/* Sums that give the same bits for any thread count: fixed blocks summed in
 * parallel, then the block sums added in order. (An OpenMP reduction would
 * add in an order that depends on the thread count.) */
#include "sim_internal.h"

double det_sum(const double *v, int64_t n, double *block_sums)
{
  int64_t nb = (n + SUM_BLOCK - 1) / SUM_BLOCK;
#pragma omp parallel for schedule(static)
  for (int64_t b = 0; b < nb; b++) {
    int64_t end = (b + 1) * SUM_BLOCK < n ? (b + 1) * SUM_BLOCK : n;
    double s = 0;
    for (int64_t i = b * SUM_BLOCK; i < end; i++) s += v[i];
    block_sums[b] = s;
  }
  double total = 0;
  for (int64_t b = 0; b < nb; b++) total += block_sums[b];
  return total;
}

/* Both arrays' block sums (own: only the blocks flagged, the others 0; NULL: all). */
static void block_sums2(const double *a, const double *b, int64_t n, int diff, double *block_sums, const uint8_t *own)
{
  int64_t nb = (n + SUM_BLOCK - 1) / SUM_BLOCK;
  double *sa = block_sums, *sb = block_sums + nb;
#pragma omp parallel for schedule(static)
  for (int64_t blk = 0; blk < nb; blk++) {
    int64_t end = (blk + 1) * SUM_BLOCK < n ? (blk + 1) * SUM_BLOCK : n;
    double x = 0, y = 0;
    if (own && !own[blk]) end = 0;
    if (diff)
      for (int64_t i = blk * SUM_BLOCK; i < end; i++) x += a[i], y += b[i] - a[i];
    else
      for (int64_t i = blk * SUM_BLOCK; i < end; i++) x += a[i], y += b[i];
    sa[blk] = x, sb[blk] = y;
  }
}

static void add_blocks2(const double *block_sums, int64_t n, double *sum_a, double *sum_b)
{
  int64_t nb = (n + SUM_BLOCK - 1) / SUM_BLOCK;
  double ta = 0, tb = 0;
  for (int64_t blk = 0; blk < nb; blk++) ta += block_sums[blk], tb += block_sums[nb + blk];
  *sum_a = ta, *sum_b = tb;
}

void det_sum2(const double *a, const double *b, int64_t n, int diff, double *block_sums, double *sum_a, double *sum_b)
{
  block_sums2(a, b, n, diff, block_sums, NULL);
  add_blocks2(block_sums, n, sum_a, sum_b);
}

fdem_status det_sum2_ranks(const double *a, const double *b, int64_t n, int diff, double *block_sums, const uint8_t *own,
                           double *sum_a, double *sum_b, fdem_error *err)
{
  block_sums2(a, b, n, diff, block_sums, own);
  fdem_status st = fdem_comm_gather_blocks(block_sums, 2 * ((n + SUM_BLOCK - 1) / SUM_BLOCK), err);
  add_blocks2(block_sums, n, sum_a, sum_b);
  return st;
}
