/*
 * output.c -- libmemshell's VTK XML output for ParaView: the evaluated
 * surface as a StructuredGrid (.vts, ASCII, Float64) with the built-in
 * quantities as point data (and the area multiplier q, constant on an
 * element, as cell data), and a Collection (.pvd) of steps.  Points
 * are evaluated from the B-spline (not the control net), sub points per
 * element each way; the periodic seam is written twice so the surface
 * closes.
 */
#include "shell_int.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int ms_write_vts(ms_shell *s, const char *path, int sub) {
  if (sub < 1 || sub > 64)
    return ms__fail(s, "VTK output: %d points an element (1..64)", sub);
  int n0 = s->ne[0] * sub, n1 = s->ne[1] * sub, np = (n0 + 1) * (n1 + 1);
  double *pts = malloc((size_t)np * 3 * sizeof *pts);
  double *q = malloc((size_t)np * MEMSHELL_NQUANT * sizeof *q);
  if (!pts || !q) {
    free(pts);
    free(q);
    return ms__fail(s, "VTK output: out of memory for %d points", np);
  }
  double z[MEMSHELL_NK], ref[MEMSHELL_NK];
  for (int j = 0; j <= n1; j++)
    for (int i = 0; i <= n0; i++) {
      int k = i + (n0 + 1) * j;
      ms__eval(s, (double)(i % n0) / n0, (double)j / n1, z, ref);
      memcpy(pts + 3 * k, z, 3 * sizeof *z);
      s->prob->quantities(z, ref, q + MEMSHELL_NQUANT * k);
    }
  FILE *fp = fopen(path, "w");
  if (!fp) {
    free(pts);
    free(q);
    return ms__fail(s, "cannot write %s: %s", path, strerror(errno));
  }
  fprintf(fp, "<?xml version=\"1.0\"?>\n"
              "<VTKFile type=\"StructuredGrid\" version=\"0.1\" "
              "byte_order=\"LittleEndian\">\n"
              "<StructuredGrid WholeExtent=\"0 %d 0 %d 0 0\">\n"
              "<Piece Extent=\"0 %d 0 %d 0 0\">\n"
              "<PointData Scalars=\"H\" Normals=\"normal\">\n",
          n0, n1, n0, n1);
  static const char *const names[4] = {"H", "K", "J", "I1"};
  for (int c = 0; c < 4; c++) {
    fprintf(fp, "<DataArray type=\"Float64\" Name=\"%s\" format=\"ascii\">\n",
            names[c]);
    for (int k = 0; k < np; k++)
      fprintf(fp, "%.17g\n", q[MEMSHELL_NQUANT * k + c]);
    fputs("</DataArray>\n", fp);
  }
  fputs("<DataArray type=\"Float64\" Name=\"normal\" NumberOfComponents=\"3\" "
        "format=\"ascii\">\n", fp);
  for (int k = 0; k < np; k++)
    fprintf(fp, "%.17g %.17g %.17g\n", q[MEMSHELL_NQUANT * k + 4],
            q[MEMSHELL_NQUANT * k + 5], q[MEMSHELL_NQUANT * k + 6]);
  fputs("</DataArray>\n</PointData>\n", fp);
  if (s->qal) { /* the area multiplier, constant on each element's cells */
    fputs("<CellData Scalars=\"q\">\n"
          "<DataArray type=\"Float64\" Name=\"q\" format=\"ascii\">\n", fp);
    for (int j = 0; j < n1; j++)
      for (int i = 0; i < n0; i++)
        fprintf(fp, "%.17g\n", s->qal[(j / sub) * s->ne[0] + i / sub]);
    fputs("</DataArray>\n</CellData>\n", fp);
  }
  fputs("<Points>\n"
        "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
        fp);
  for (int k = 0; k < np; k++)
    fprintf(fp, "%.17g %.17g %.17g\n", pts[3 * k], pts[3 * k + 1], pts[3 * k + 2]);
  fputs("</DataArray>\n</Points>\n</Piece>\n</StructuredGrid>\n</VTKFile>\n", fp);
  free(pts);
  free(q);
  if (ferror(fp) | (fclose(fp) != 0))
    return ms__fail(s, "writing %s failed", path);
  return 0;
}

/* a file name for an XML attribute: no quotes, '<' or '&' */
static int xml_safe(const char *f) { return !strpbrk(f, "\"<>&"); }

int ms_write_pvd(const char *path, int n, const char *const *files,
                 const double *steps, char *msg, int msg_size) {
  for (int i = 0; i < n; i++)
    if (!xml_safe(files[i])) {
      snprintf(msg, (size_t)msg_size, "pvd: file name %s has a character "
               "XML would need escaped (\" < > &)", files[i]);
      return 1;
    }
  FILE *fp = fopen(path, "w");
  if (!fp) {
    snprintf(msg, (size_t)msg_size, "cannot write %s: %s", path, strerror(errno));
    return 1;
  }
  fputs("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" "
        "byte_order=\"LittleEndian\">\n<Collection>\n", fp);
  for (int i = 0; i < n; i++)
    fprintf(fp, "<DataSet timestep=\"%.17g\" group=\"\" part=\"0\" file=\"%s\"/>\n",
            steps[i], files[i]);
  fputs("</Collection>\n</VTKFile>\n", fp);
  if (ferror(fp) | (fclose(fp) != 0)) {
    snprintf(msg, (size_t)msg_size, "writing %s failed", path);
    return 1;
  }
  return 0;
}
