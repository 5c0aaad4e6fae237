/* ----------------------------------------------------------------------
   FAM for LAMMPS: the reference values in data files (FixFAMReference,
   see fix_fam_reference.h; docs/styles/angle_fam.md, "Restart").

   write_data writes, in the header, LAMMPS's "extra bond/angle/dihedral/
   improper/special per atom" lines (the spare capacity of this run, which
   fix fam/topology needs: read_data sizes the arrays to the file's counts
   plus these) and

     N FAM reference sets

   and, after the topology sections, the section "FAM References" with one
   line per interaction, keyed by the atom IDs of the interaction in the
   order of its topology slot (not by slot index or atom order, so the file
   does not depend on the number of ranks or on newton_bond):

     angle    i j k    cos(theta0) r0_ik
     dihedral i j k l  cos(phi0)
     improper c a b d  cos(xi0)_0 cos(xi0)_1 cos(xi0)_2

   Values are printed with 17 significant digits (exact round trip); -2
   (FAM_UNSET) marks a value not yet captured.  Each interaction is written
   once, from the copy on its 2nd atom (the storage atom with newton_bond on;
   with newton_bond off every atom of it holds a copy).

   read_data passes the header line and the section to the fix through its
   keyword "fix FAM_REFERENCE "FAM reference sets" "FAM References"" (the
   command fam_read_data does this, fam_read_data.cpp).  read_data reads fix
   sections before the topology sections, so the lines are kept on every
   rank until the next init() (the first run, minimize or write_data); there
   every rank sets the values of the slots of its local atoms that hold the
   interaction with these atom IDs.  Lines that match no interaction are
   reported with a warning.
------------------------------------------------------------------------- */

#include "fix_fam_reference.h"
#include "fam_kinds.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "utils.h"

#include <cstring>
#include <string>
#include <vector>

using namespace LAMMPS_NS;

namespace {
const char *const DATA_KIND[3] = {"angle", "dihedral", "improper"};
constexpr int DATA_COLS = 8;    // kind, 4 atom IDs, 3 values
}    // namespace

/* ----------------------------------------------------------------------
   slot m of local atom i is the copy of its interaction that is written
------------------------------------------------------------------------- */

int FixFAMReference::data_writes(int kind, int i, int m)
{
  int *num, **type;
  tagint **at[4];
  topo_arrays(kind, num, type, at);
  return type[i][m] > 0 && at[1][i][m] == atom->tag[i];
}

/* ---------------------------------------------------------------------- */

bigint FixFAMReference::count_data_lines()
{
  bigint mine = local_data_lines(), all = 0;
  MPI_Allreduce(&mine, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  return all;
}

int FixFAMReference::local_data_lines()
{
  int n = 0;
  const int nlocal = atom->nlocal;
  for (int k = 0; k < NKIND; k++) {
    if (maxslot[k] <= 0) continue;
    int *num, **type;
    tagint **at[4];
    topo_arrays(k, num, type, at);
    for (int i = 0; i < nlocal; i++) {
      const int ns = num[i] < maxslot[k] ? num[i] : maxslot[k];
      for (int m = 0; m < ns; m++) n += data_writes(k, i, m);
    }
  }
  return n;
}

/* ----------------------------------------------------------------------
   spare per-atom capacity: LAMMPS's own "extra ... per atom" header lines,
   so that read_data of the file allocates what this run has (fix
   fam/topology adds bonds and configurations; read_data would otherwise
   size the arrays to the counts in the file)
------------------------------------------------------------------------- */

void FixFAMReference::count_data_extra()
{
  int mine[5] = {0, 0, 0, 0, 0}, all[5];
  const int nlocal = atom->nlocal;
  int *nums[4] = {atom->num_bond, atom->num_angle, atom->num_dihedral, atom->num_improper};
  for (int c = 0; c < 4; c++)
    if (nums[c])
      for (int i = 0; i < nlocal; i++) mine[c] = MAX(mine[c], nums[c][i]);
  if (atom->nspecial)
    for (int i = 0; i < nlocal; i++) mine[4] = MAX(mine[4], atom->nspecial[i][2]);
  MPI_Allreduce(mine, all, 5, MPI_INT, MPI_MAX, world);
  const int cap[5] = {atom->bond_per_atom, atom->angle_per_atom, atom->dihedral_per_atom,
                      atom->improper_per_atom, atom->maxspecial};
  for (int c = 0; c < 5; c++) data_extra[c] = MAX(0, cap[c] - all[c]);
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::write_data_header(FILE *fp, int /*mth*/)
{
  static const char *const what[5] = {"bond", "angle", "dihedral", "improper", "special"};
  for (int c = 0; c < 5; c++) fprintf(fp, "%d extra %s per atom\n", data_extra[c], what[c]);
  fprintf(fp, BIGINT_FORMAT " %s\n", ndata_write, DATA_HEADER);
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::write_data_section_size(int /*mth*/, int &nx, int &ny)
{
  check_width();
  nx = local_data_lines();
  ny = DATA_COLS;
}

/* ----------------------------------------------------------------------
   rows: kind, 4 atom IDs (ubuf), 3 values (FAM_UNSET where not captured or
   where the slot's key does not match its atom IDs)
------------------------------------------------------------------------- */

void FixFAMReference::write_data_section_pack(int /*mth*/, double **buf)
{
  const int nlocal = atom->nlocal;
  int row = 0;
  for (int k = 0; k < NKIND; k++) {
    if (maxslot[k] <= 0) continue;
    int *num, **type;
    tagint **at[4];
    topo_arrays(k, num, type, at);
    const int na = FAMKinds::NATOM[k], nv = NVAL[k];
    for (int i = 0; i < nlocal; i++) {
      const int ns = num[i] < maxslot[k] ? num[i] : maxslot[k];
      for (int m = 0; m < ns; m++) {
        if (!data_writes(k, i, m)) continue;
        double *r = buf[row++];
        tagint tags[4] = {0, 0, 0, 0};
        for (int a = 0; a < na; a++) tags[a] = at[a][i][m];
        r[0] = k;
        for (int a = 0; a < 4; a++) r[1 + a] = ubuf(tags[a]).d;
        const bigint kk = rowinit[i] ? key[k][i][m] : 0;
        const bool valid = rowinit[i] && (kk == 0 || kk == tag_key(tags, na));
        for (int v = 0; v < 3; v++)
          r[5 + v] = (valid && v < nv) ? ref[k][i][m * nv + v] : FAM_UNSET;
      }
    }
  }
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::write_data_section_keyword(int /*mth*/, FILE *fp)
{
  fprintf(fp, "\n%s\n\n", DATA_SECTION);
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::write_data_section(int /*mth*/, FILE *fp, int n, double **buf, int /*index*/)
{
  for (int row = 0; row < n; row++) {
    const double *r = buf[row];
    const int k = static_cast<int>(r[0]);
    fprintf(fp, "%s", DATA_KIND[k]);
    for (int a = 0; a < FAMKinds::NATOM[k]; a++)
      fprintf(fp, " " TAGINT_FORMAT, static_cast<tagint>(ubuf(r[1 + a]).i));
    for (int v = 0; v < NVAL[k]; v++) fprintf(fp, " %.17g", r[5 + v]);
    fprintf(fp, "\n");
  }
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::read_data_header(char *line)
{
  auto words = utils::split_words(utils::trim_comment(line));
  if (words.size() < 2)
    error->all(FLERR, "Fix FAM/REFERENCE: invalid data file header line '{}' (expected 'N {}')",
               utils::trim(line), DATA_HEADER);
  ndata_read = utils::bnumeric(FLERR, words[0], false, lmp);
  if (ndata_read < 0)
    error->all(FLERR, "Fix FAM/REFERENCE: negative count in data file header line '{}'",
               utils::trim(line));
}

/* ---------------------------------------------------------------------- */

bigint FixFAMReference::read_data_skip_lines(char * /*keyword*/)
{
  return ndata_read;
}

/* ----------------------------------------------------------------------
   n lines of the section: read_data reads fix sections in its first pass,
   before the topology sections, so the lines are kept on every rank and
   applied in init() (apply_pending)
------------------------------------------------------------------------- */

void FixFAMReference::read_data_section(char * /*keyword*/, int n, char *buf, tagint id_offset)
{
  char *next = buf;
  for (int l = 0; l < n; l++) {
    char *eol = strchr(next, '\n');
    if (!eol) error->all(FLERR, "Fix FAM/REFERENCE: unexpected end of the {} section", DATA_SECTION);
    *eol = '\0';
    const std::string line = utils::trim(utils::trim_comment(next));
    next = eol + 1;

    auto words = utils::split_words(line);
    int k = -1;
    if (!words.empty())
      for (int kk = 0; kk < NKIND; kk++)
        if (words[0] == DATA_KIND[kk]) k = kk;
    if (k < 0 || static_cast<int>(words.size()) != 1 + FAMKinds::NATOM[k] + NVAL[k])
      error->all(FLERR,
                 "Fix FAM/REFERENCE: invalid line '{}' in the {} section of the data file "
                 "(expected 'angle i j k cos0 r0', 'dihedral i j k l cos0' or 'improper c a b d "
                 "cos0 cos1 cos2')",
                 line, DATA_SECTION);
    DataRef d;
    d.kind = k;
    for (int a = 0; a < 4; a++) d.tags[a] = 0;
    for (int v = 0; v < 3; v++) d.vals[v] = FAM_UNSET;
    for (int a = 0; a < FAMKinds::NATOM[k]; a++)
      d.tags[a] = utils::tnumeric(FLERR, words[1 + a], false, lmp) + id_offset;
    for (int v = 0; v < NVAL[k]; v++) d.vals[v] = utils::numeric(FLERR, words[1 + FAMKinds::NATOM[k] + v], false, lmp);
    pending.push_back(d);
  }
}

/* ----------------------------------------------------------------------
   values read from a data file into every local copy of each interaction;
   lines that match no interaction (topology changed since read_data by a
   command that does not know FAM) are counted and reported
------------------------------------------------------------------------- */

void FixFAMReference::apply_pending()
{
  int any = pending.empty() ? 0 : 1;
  int all = 0;
  MPI_Allreduce(&any, &all, 1, MPI_INT, MPI_MAX, world);
  if (!all) return;

  check_width();
  const int nlocal = atom->nlocal;
  const int n = static_cast<int>(pending.size());
  std::vector<int> found(n, 0), hit(n, 0);
  for (int l = 0; l < n; l++) {
    const DataRef &d = pending[l];
    const int k = d.kind, na = FAMKinds::NATOM[k], nv = NVAL[k];
    if (maxslot[k] <= 0) continue;
    for (int a = 0; a < na; a++) {
      const int i = atom->map(d.tags[a]);
      if (i < 0 || i >= nlocal) continue;
      const int m = find_slot(k, i, d.tags);
      if (m < 0) continue;
      ensure_row(i);
      for (int v = 0; v < nv; v++) ref[k][i][m * nv + v] = d.vals[v];
      key[k][i][m] = tag_key(d.tags, na);
      stale[k] = 1;
      found[l] = 1;
    }
  }
  MPI_Allreduce(found.data(), hit.data(), n, MPI_INT, MPI_MAX, world);
  bigint nmiss = 0;
  int first = -1;
  for (int l = 0; l < n; l++)
    if (!hit[l]) {
      nmiss++;
      if (first < 0) first = l;
    }
  if (nmiss && comm->me == 0) {
    const DataRef &d = pending[first];
    error->warning(FLERR,
                   "Fix FAM/REFERENCE: {} of {} line(s) of the data file's {} section match no "
                   "interaction (first: {} {} {} {} {}); the topology was changed after "
                   "read_data or is not the one the file was written with",
                   nmiss, n, DATA_SECTION, DATA_KIND[d.kind], d.tags[0], d.tags[1], d.tags[2],
                   d.tags[3]);
  }
  pending.clear();
  pending.shrink_to_fit();
}
