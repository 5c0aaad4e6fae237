/* ----------------------------------------------------------------------
   FAM for LAMMPS: fix fam/damping.  See fix_fam_damping.h and
   docs/styles/fix_fam_damping.md.
------------------------------------------------------------------------- */

#include "fix_fam_damping.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"

#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ---------------------------------------------------------------------- */

FixFAMDamping::FixFAMDamping(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), iswall(nullptr), nmax(0), fdamp(nullptr), dissipated(0.0), insetup(0)
{
  if (narg < 6) utils::missing_cmd_args(FLERR, "fix fam/damping", error);
  f_pp = utils::numeric(FLERR, arg[3], false, lmp);
  f_ub = utils::numeric(FLERR, arg[4], false, lmp);
  f_ps = utils::numeric(FLERR, arg[5], false, lmp);
  if (f_pp < 0.0 || f_ub < 0.0 || f_ps < 0.0)
    error->all(FLERR, "Illegal fix fam/damping command: damping coefficients must be >= 0");

  const int ntypes = atom->ntypes;
  memory->create(iswall, ntypes + 1, "fam/damping:iswall");
  for (int t = 0; t <= ntypes; t++) iswall[t] = 0;
  if (ntypes >= 2) iswall[2] = 1;    // project data layout: type 2 is the wall

  int iarg = 6;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "walltypes") == 0) {
      for (int t = 0; t <= ntypes; t++) iswall[t] = 0;
      iarg++;
      while (iarg < narg && utils::is_integer(arg[iarg])) {
        int t = utils::inumeric(FLERR, arg[iarg], false, lmp);
        if (t < 1 || t > ntypes)
          error->all(FLERR, "Illegal fix fam/damping walltypes: atom type {} out of range 1-{}",
                     t, ntypes);
        iswall[t] = 1;
        iarg++;
      }
    } else {
      error->all(FLERR, "Illegal fix fam/damping command: unknown keyword {}", arg[iarg]);
    }
  }

  scalar_flag = 1;
  global_freq = 1;
  extscalar = 1;
  comm_reverse = 3;
}

/* ---------------------------------------------------------------------- */

FixFAMDamping::~FixFAMDamping()
{
  memory->destroy(iswall);
  memory->destroy(fdamp);
}

/* ---------------------------------------------------------------------- */

int FixFAMDamping::setmask()
{
  int mask = 0;
  mask |= POST_FORCE;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixFAMDamping::init()
{
  if (atom->molecular != Atom::MOLECULAR)
    error->all(FLERR, "Fix fam/damping requires a molecular atom style (atom_style molecular)");
  if (!comm->ghost_velocity)
    error->all(FLERR, "Fix fam/damping requires ghost velocities: use comm_modify vel yes");
  if (f_ub > 0.0 && atom->nangletypes > 0 && !force->angle)
    error->all(FLERR, "Fix fam/damping with f_ub > 0 requires an angle style (angle_style fam)");
  if (!force->bond) error->all(FLERR, "Fix fam/damping requires a bond style (bond_style fam)");
}

/* ---------------------------------------------------------------------- */

void FixFAMDamping::setup(int vflag)
{
  insetup = 1;    // the setup force is not a time step: no dissipation tallied
  post_force(vflag);
  insetup = 0;
}

/* ---------------------------------------------------------------------- */

void FixFAMDamping::post_force(int)
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  const int newton_bond = force->newton_bond;
  if (atom->nmax > nmax) {
    nmax = atom->nmax;
    memory->destroy(fdamp);
    memory->create(fdamp, nmax, 3, "fam/damping:fdamp");
  }
  const int nzero = newton_bond ? nall : nlocal;
  for (int i = 0; i < nzero; i++) fdamp[i][0] = fdamp[i][1] = fdamp[i][2] = 0.0;

  double **v = atom->v;
  double **f = atom->f;
  int *type = atom->type;
  int *mask = atom->mask;

  // bonds: pairwise f_pp between aggregate atoms, f_ps on the aggregate atom of a wall bond

  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  for (int n = 0; n < nbondlist; n++) {
    const int i1 = bondlist[n][0], i2 = bondlist[n][1];
    if (bondlist[n][2] <= 0) continue;
    const int w1 = iswall[type[i1]], w2 = iswall[type[i2]];
    const bool own1 = newton_bond || i1 < nlocal, own2 = newton_bond || i2 < nlocal;
    if (!w1 && !w2) {
      for (int d = 0; d < 3; d++) {
        const double fd = -f_pp * (v[i1][d] - v[i2][d]);
        if (own1) fdamp[i1][d] += fd;
        if (own2) fdamp[i2][d] -= fd;
      }
    } else if (w1 != w2) {
      const int a = w1 ? i2 : i1;
      const bool own = w1 ? own2 : own1;
      if (own)
        for (int d = 0; d < 3; d++) fdamp[a][d] -= f_ps * v[a][d];
    }
  }

  // Urey-Bradley partners: the outer pair of every tee

  if (f_ub != 0.0) {
    int **anglelist = neighbor->anglelist;
    const int nanglelist = neighbor->nanglelist;
    for (int n = 0; n < nanglelist; n++) {
      const int i1 = anglelist[n][0], i3 = anglelist[n][2];
      if (anglelist[n][3] <= 0) continue;
      const bool own1 = newton_bond || i1 < nlocal, own3 = newton_bond || i3 < nlocal;
      for (int d = 0; d < 3; d++) {
        const double fd = -f_ub * (v[i1][d] - v[i3][d]);
        if (own1) fdamp[i1][d] += fd;
        if (own3) fdamp[i3][d] -= fd;
      }
    }
  }

  if (newton_bond) comm->reverse_comm(this);

  double power = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit) || iswall[type[i]]) continue;    // walls are frozen
    f[i][0] += fdamp[i][0];
    f[i][1] += fdamp[i][1];
    f[i][2] += fdamp[i][2];
    power += fdamp[i][0] * v[i][0] + fdamp[i][1] * v[i][1] + fdamp[i][2] * v[i][2];
  }
  // energy removed by damping (v is the half-step velocity here)
  if (update->whichflag == 1 && !insetup) dissipated -= power * update->dt;
}

/* ---------------------------------------------------------------------- */

double FixFAMDamping::compute_scalar()
{
  double all = 0.0;
  MPI_Allreduce(&dissipated, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

/* ---------------------------------------------------------------------- */

int FixFAMDamping::pack_reverse_comm(int n, int first, double *buf)
{
  int m = 0;
  for (int i = first; i < first + n; i++) {
    buf[m++] = fdamp[i][0];
    buf[m++] = fdamp[i][1];
    buf[m++] = fdamp[i][2];
  }
  return m;
}

void FixFAMDamping::unpack_reverse_comm(int n, int *list, double *buf)
{
  int m = 0;
  for (int ii = 0; ii < n; ii++) {
    const int j = list[ii];
    fdamp[j][0] += buf[m++];
    fdamp[j][1] += buf[m++];
    fdamp[j][2] += buf[m++];
  }
}

/* ---------------------------------------------------------------------- */

double FixFAMDamping::memory_usage()
{
  return (double) nmax * 3 * sizeof(double);
}
