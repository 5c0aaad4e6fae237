/* ----------------------------------------------------------------------
   FAM for LAMMPS: bond_style fam.  See docs/styles/bond_fam.md.
------------------------------------------------------------------------- */

#include "bond_fam.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

BondFAM::BondFAM(LAMMPS *lmp) : Bond(lmp), k_s(nullptr), r0(nullptr), y_cr(nullptr)
{
  writedata = 1;
  born_matrix_enable = 1;
}

/* ---------------------------------------------------------------------- */

BondFAM::~BondFAM()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(k_s);
    memory->destroy(r0);
    memory->destroy(y_cr);
  }
}

/* ---------------------------------------------------------------------- */

void BondFAM::compute(int eflag, int vflag)
{
  int i1, i2, n, type;
  double delx, dely, delz, ebond, fbond, rsq, r, dr;

  ebond = 0.0;
  ev_init(eflag, vflag);

  double **x = atom->x;
  double **f = atom->f;
  int **bondlist = neighbor->bondlist;
  int nbondlist = neighbor->nbondlist;
  int nlocal = atom->nlocal;
  int newton_bond = force->newton_bond;

  for (n = 0; n < nbondlist; n++) {
    i1 = bondlist[n][0];
    i2 = bondlist[n][1];
    type = bondlist[n][2];

    delx = x[i1][0] - x[i2][0];
    dely = x[i1][1] - x[i2][1];
    delz = x[i1][2] - x[i2][2];

    rsq = delx * delx + dely * dely + delz * delz;
    r = sqrt(rsq);
    dr = r - r0[type];

    // force on i1 = -dE/dr * del/r; coincident atoms: direction undefined, zero force
    fbond = (r > 0.0) ? -k_s[type] * dr / r : 0.0;
    if (eflag) ebond = 0.5 * k_s[type] * dr * dr;

    if (newton_bond || i1 < nlocal) {
      f[i1][0] += delx * fbond;
      f[i1][1] += dely * fbond;
      f[i1][2] += delz * fbond;
    }
    if (newton_bond || i2 < nlocal) {
      f[i2][0] -= delx * fbond;
      f[i2][1] -= dely * fbond;
      f[i2][2] -= delz * fbond;
    }

    if (evflag) ev_tally(i1, i2, nlocal, newton_bond, ebond, fbond, delx, dely, delz);
  }
}

/* ---------------------------------------------------------------------- */

void BondFAM::allocate()
{
  allocated = 1;
  const int np1 = atom->nbondtypes + 1;
  memory->create(k_s, np1, "bond:k_s");
  memory->create(r0, np1, "bond:r0");
  memory->create(y_cr, np1, "bond:y_cr");
  memory->create(setflag, np1, "bond:setflag");
  for (int i = 1; i < np1; i++) setflag[i] = 0;
}

/* ----------------------------------------------------------------------
   bond_coeff T k_s r0 y_cr
------------------------------------------------------------------------- */

void BondFAM::coeff(int narg, char **arg)
{
  if (narg != 4)
    error->all(FLERR,
               "Incorrect args for bond coefficients: bond_style fam expects 3 values "
               "(k_s r0 y_cr) after the bond type, got {}",
               narg - 1);
  if (!allocated) allocate();

  int ilo, ihi;
  utils::bounds(FLERR, arg[0], 1, atom->nbondtypes, ilo, ihi, error);

  double k_one = utils::numeric(FLERR, arg[1], false, lmp);
  double r0_one = utils::numeric(FLERR, arg[2], false, lmp);
  double ycr_one = utils::numeric(FLERR, arg[3], false, lmp);

  if (k_one < 0.0)
    error->all(FLERR, "Incorrect args for bond coefficients: bond_style fam k_s = {} < 0", k_one);
  if (r0_one <= 0.0)
    error->all(FLERR, "Incorrect args for bond coefficients: bond_style fam r0 = {} <= 0", r0_one);
  if (ycr_one <= r0_one)
    error->all(FLERR,
               "Incorrect args for bond coefficients: bond_style fam y_cr = {} must exceed "
               "r0 = {}",
               ycr_one, r0_one);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    k_s[i] = k_one;
    r0[i] = r0_one;
    y_cr[i] = ycr_one;
    setflag[i] = 1;
    count++;
  }
  if (count == 0)
    error->all(FLERR, "Incorrect args for bond coefficients: bond_style fam: no types");
}

/* ----------------------------------------------------------------------
   named check of the coefficients before Bond::init()'s generic one
------------------------------------------------------------------------- */

void BondFAM::init()
{
  if (atom->nbondtypes) {
    if (!allocated)
      error->all(FLERR,
                 "Bond coeffs for bond_style fam are not set (need bond_coeff T k_s r0 y_cr)");
    for (int i = 1; i <= atom->nbondtypes; i++)
      if (setflag[i] == 0)
        error->all(FLERR, "Bond coeffs for bond_style fam are not set for bond type {}", i);
  }
  Bond::init();
}

/* ---------------------------------------------------------------------- */

double BondFAM::equilibrium_distance(int i)
{
  return r0[i];
}

/* ---------------------------------------------------------------------- */

void BondFAM::write_restart(FILE *fp)
{
  fwrite(&k_s[1], sizeof(double), atom->nbondtypes, fp);
  fwrite(&r0[1], sizeof(double), atom->nbondtypes, fp);
  fwrite(&y_cr[1], sizeof(double), atom->nbondtypes, fp);
}

/* ---------------------------------------------------------------------- */

void BondFAM::read_restart(FILE *fp)
{
  allocate();
  if (comm->me == 0) {
    utils::sfread(FLERR, &k_s[1], sizeof(double), atom->nbondtypes, fp, nullptr, error);
    utils::sfread(FLERR, &r0[1], sizeof(double), atom->nbondtypes, fp, nullptr, error);
    utils::sfread(FLERR, &y_cr[1], sizeof(double), atom->nbondtypes, fp, nullptr, error);
  }
  MPI_Bcast(&k_s[1], atom->nbondtypes, MPI_DOUBLE, 0, world);
  MPI_Bcast(&r0[1], atom->nbondtypes, MPI_DOUBLE, 0, world);
  MPI_Bcast(&y_cr[1], atom->nbondtypes, MPI_DOUBLE, 0, world);
  for (int i = 1; i <= atom->nbondtypes; i++) setflag[i] = 1;
}

/* ---------------------------------------------------------------------- */

void BondFAM::write_data(FILE *fp)
{
  for (int i = 1; i <= atom->nbondtypes; i++)
    fprintf(fp, "%d %.15g %.15g %.15g\n", i, k_s[i], r0[i], y_cr[i]);
}

/* ---------------------------------------------------------------------- */

double BondFAM::single(int type, double rsq, int /*i*/, int /*j*/, double &fforce)
{
  const double r = sqrt(rsq);
  const double dr = r - r0[type];
  fforce = (r > 0.0) ? -k_s[type] * dr / r : 0.0;
  return 0.5 * k_s[type] * dr * dr;
}

/* ---------------------------------------------------------------------- */

void BondFAM::born_matrix(int type, double rsq, int /*i*/, int /*j*/, double &du, double &du2)
{
  const double r = sqrt(rsq);
  du = k_s[type] * (r - r0[type]);
  du2 = k_s[type];
}

/* ---------------------------------------------------------------------- */

void *BondFAM::extract(const char *str, int &dim)
{
  dim = 1;
  if (strcmp(str, "k_s") == 0) return (void *) k_s;
  if (strcmp(str, "r0") == 0) return (void *) r0;
  if (strcmp(str, "y_cr") == 0) return (void *) y_cr;
  return nullptr;
}
