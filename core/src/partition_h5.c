/* partition.h5 + partition.xmf: a partition to look at in ParaView
 * (fdem/partition.h). The mesh is the model's reference configuration, as
 * in results.h5 (docs/results.md). */
#include <hdf5.h>
#include <stdio.h>
#include <stdlib.h>

#include "fdem/partition.h"

static int write_array(hid_t file, const char *name, hid_t type, int64_t rows, int cols, const void *data)
{
  hsize_t dims[2] = {(hsize_t)rows, (hsize_t)cols};
  hid_t space = H5Screate_simple(cols > 1 ? 2 : 1, dims, NULL);
  hid_t ds = space < 0 ? -1 : H5Dcreate2(file, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  herr_t st = ds < 0 ? -1 : H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  if (ds >= 0) H5Dclose(ds);
  if (space >= 0) H5Sclose(space);
  return st < 0 ? -1 : 0;
}

static int write_xmf(const char *path, const fdem_partition *p)
{
  FILE *f = fopen(path, "w");
  if (!f) return -1;
  long long nt = (long long)p->n_tets, nn = (long long)p->n_nodes;
  fprintf(f, "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n  <Grid Name=\"partition_%d\" GridType=\"Uniform\">\n"
             "   <Topology TopologyType=\"Tetrahedron\" NumberOfElements=\"%lld\" NodesPerElement=\"4\">\n"
             "    <DataItem Dimensions=\"%lld 4\" NumberType=\"Int\" Precision=\"8\" Format=\"HDF\">partition.h5:/tets</DataItem>\n"
             "   </Topology>\n   <Geometry GeometryType=\"XYZ\">\n"
             "    <DataItem Dimensions=\"%lld 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">partition.h5:/nodes</DataItem>\n"
             "   </Geometry>\n",
          p->parts, nt, nt, nn);
  const char *cell[2] = {"tet_rank", "tet_weight"};
  for (int a = 0; a < 2; a++)
    fprintf(f, "   <Attribute Name=\"%s\" AttributeType=\"Scalar\" Center=\"Cell\">\n"
               "    <DataItem Dimensions=\"%lld\" NumberType=\"Int\" Precision=\"%d\" Format=\"HDF\">partition.h5:/%s</DataItem>\n"
               "   </Attribute>\n",
            cell[a], nt, a ? 8 : 4, cell[a]);
  fprintf(f, "   <Attribute Name=\"node_rank\" AttributeType=\"Scalar\" Center=\"Node\">\n"
             "    <DataItem Dimensions=\"%lld\" NumberType=\"Int\" Precision=\"4\" Format=\"HDF\">partition.h5:/node_rank</DataItem>\n"
             "   </Attribute>\n  </Grid>\n </Domain>\n</Xdmf>\n",
          nn);
  int bad = ferror(f) != 0;
  return (fclose(f) != 0 || bad) ? -1 : 0;
}

fdem_status fdem_partition_write(const fdem_partition *p, const fdem_model *m, const char *dir, fdem_error *err)
{
  char h5[1100], xmf[1100];
  if (snprintf(h5, sizeof h5, "%s/partition.h5", dir) >= (int)sizeof h5 ||
      snprintf(xmf, sizeof xmf, "%s/partition.xmf", dir) >= (int)sizeof xmf)
    return fdem_fail(err, FDEM_ERR_IO, "%s: the folder's name is too long", dir);
  double *xyz = malloc((size_t)(3 * m->n_nodes + 1) * sizeof *xyz);
  if (!xyz) return fdem_fail(err, FDEM_ERR_NOMEM, "out of memory writing the partition");
  for (int64_t n = 0; n < m->n_nodes; n++) xyz[3 * n] = m->x0[n], xyz[3 * n + 1] = m->y0[n], xyz[3 * n + 2] = m->z0[n];
  H5Eset_auto2(H5E_DEFAULT, NULL, NULL); /* our message, not HDF5's error stack */
  hid_t file = H5Fcreate(h5, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  int bad = file < 0;
  if (!bad) {
    bad |= write_array(file, "nodes", H5T_NATIVE_DOUBLE, m->n_nodes, 3, xyz);
    bad |= write_array(file, "tets", H5T_NATIVE_INT64, m->n_tets, 4, m->tet);
    bad |= write_array(file, "tet_rank", H5T_NATIVE_INT32, m->n_tets, 1, p->tet_part);
    bad |= write_array(file, "tet_weight", H5T_NATIVE_INT64, m->n_tets, 1, p->tet_weight);
    bad |= write_array(file, "node_rank", H5T_NATIVE_INT32, m->n_nodes, 1, p->node_part);
    bad |= H5Fclose(file) < 0;
  }
  free(xyz);
  if (bad)
    return fdem_fail(err, FDEM_ERR_IO, "%s: cannot write the partition (the folder unwritable, a folder of that name, or the disk full?)", h5);
  if (write_xmf(xmf, p)) return fdem_fail(err, FDEM_ERR_IO, "%s: cannot write", xmf);
  return FDEM_OK;
}
