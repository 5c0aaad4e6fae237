/* ----------------------------------------------------------------------
   FAM for LAMMPS: dihedral_style fam.  See docs/styles/dihedral_fam.md.

   E = S(x1) S(x2) 1/2 k_t (cos phi - cos phi0)^2 with x1 = sin^2 th_123,
   x2 = sin^2 th_234 (fam_geometry.h), A = b1 x b2, B = b2 x b3,
   b1 = x2 - x1, b2 = x3 - x2, b3 = x4 - x3.  Forces are the exact gradient,
   including the dS/dx terms; where S1 S2 = 0 the term and its force vanish.
------------------------------------------------------------------------- */

#include "dihedral_fam.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fam_every.h"
#include "fam_geometry.h"
#include "fix_fam_reference.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FAMGeom;

/* ---------------------------------------------------------------------- */

DihedralFAM::DihedralFAM(LAMMPS *lmp) : Dihedral(lmp), k_t(nullptr), fixref(nullptr), every(1)
{
  writedata = 1;
}

/* ---------------------------------------------------------------------- */

DihedralFAM::~DihedralFAM()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(k_t);
  }
}

/* ---------------------------------------------------------------------- */

// the interaction loop; SCALED: multiply the forces by w (every K, fam_every.h)
template <bool SCALED> void DihedralFAM::eval(int eflag, double w)
{
  int i1, i2, i3, i4, n, type;
  double b1[3], b2[3], b3[3], A[3], B[3], gA[3], gB[3], t1[3], t2[3];
  double G1[3], G2[3], G3[3], f1[3], f2[3], f3[3], f4[3];
  double b1sq, b2sq, b3sq, Asq, Bsq, x1s, x2s, S1, S2, dS1, dS2, sw, iAB, c, c0, dc, V;
  double edihedral;

  edihedral = 0.0;

  fixref->ensure_list(FAMKinds::DIHEDRAL);
  const double *lvals = fixref->list_vals(FAMKinds::DIHEDRAL);

  double **x = atom->x;
  double **f = atom->f;
  tagint *tag = atom->tag;
  int **dihedrallist = neighbor->dihedrallist;
  int ndihedrallist = neighbor->ndihedrallist;
  int nlocal = atom->nlocal;
  int newton_bond = force->newton_bond;

  for (n = 0; n < ndihedrallist; n++) {
    i1 = dihedrallist[n][0];
    i2 = dihedrallist[n][1];
    i3 = dihedrallist[n][2];
    i4 = dihedrallist[n][3];
    type = dihedrallist[n][4];

    sub3(x[i2], x[i1], b1);
    sub3(x[i3], x[i2], b2);
    sub3(x[i4], x[i3], b3);
    b1sq = lensq3(b1);
    b2sq = lensq3(b2);
    b3sq = lensq3(b3);
    if (b1sq == 0.0 || b2sq == 0.0 || b3sq == 0.0)
      error->one(FLERR, "Dihedral_style fam: coincident atoms in dihedral {} {} {} {} at step {}",
                 tag[i1], tag[i2], tag[i3], tag[i4], update->ntimestep);

    cross3(b1, b2, A);
    cross3(b2, b3, B);
    Asq = lensq3(A);
    Bsq = lensq3(B);
    // fast path: both tee angles inside [10, 170] deg -> S1 = S2 = 1, no dS terms
    const bool full = tee_full(Asq, b1sq, b2sq) && tee_full(Bsq, b2sq, b3sq);
    double i12 = 0.0, i23 = 0.0;
    sw = 1.0;
    S1 = S2 = 1.0;
    dS1 = dS2 = 0.0;
    x1s = x2s = 0.0;
    if (!full) {
      S1 = tee_switch(Asq, b1sq, b2sq, i12, x1s, dS1);
      S2 = tee_switch(Bsq, b2sq, b3sq, i23, x2s, dS2);
      sw = S1 * S2;
      if (sw <= 0.0) continue;    // (near-)collinear tee: term and force are zero
    }

    if (!(Asq * Bsq > 0.0)) continue;    // only reachable by under/overflow: treat as switched off
    iAB = 1.0 / sqrt(Asq * Bsq);
    c = dot3(A, B) * iAB;

    const double *ref = lvals + (bigint) n * FixFAMReference::NVAL[FAMKinds::DIHEDRAL];
    c0 = ref[0];
    if (c0 == FAM_UNSET) {
      c0 = c;
      fixref->capture(FAMKinds::DIHEDRAL, n, &c0);
    }

    dc = c - c0;
    V = 0.5 * k_t[type] * dc * dc;
    const double pref = sw * k_t[type] * dc;

    // dE/dA and dE/dB (d cos phi/dA = B/(|A||B|) - cos phi A/|A|^2)
    const double piAB = pref * iAB;
    const double pc2 = pref * c * iAB * iAB;
    const double cA = pc2 * Bsq, cB = pc2 * Asq;
    for (int d = 0; d < 3; d++) {
      gA[d] = piAB * B[d] - cA * A[d];
      gB[d] = piAB * A[d] - cB * B[d];
    }
    double e1 = 0.0, e2 = 0.0;
    if (!full) {
      e1 = 2.0 * S2 * V * dS1;    // 2 dE/dx1
      e2 = 2.0 * S1 * V * dS2;
      for (int d = 0; d < 3; d++) {
        gA[d] += e1 * i12 * A[d];
        gB[d] += e2 * i23 * B[d];
      }
    }

    // dE/db1, dE/db2, dE/db3
    cross3(b2, gA, G1);
    cross3(gA, b1, t1);
    cross3(b3, gB, t2);
    cross3(gB, b2, G3);
    for (int d = 0; d < 3; d++) G2[d] = t1[d] + t2[d];
    if (!full) {
      const double h1 = e1 * x1s / b1sq;
      const double h2 = (e1 * x1s + e2 * x2s) / b2sq;
      const double h3 = e2 * x2s / b3sq;
      for (int d = 0; d < 3; d++) {
        G1[d] -= h1 * b1[d];
        G2[d] -= h2 * b2[d];
        G3[d] -= h3 * b3[d];
      }
    }
    for (int d = 0; d < 3; d++) {
      f1[d] = G1[d];
      f2[d] = G2[d] - G1[d];
      f3[d] = G3[d] - G2[d];
      f4[d] = -G3[d];
    }
    if (SCALED)
      for (int d = 0; d < 3; d++) {
        f1[d] *= w;
        f2[d] *= w;
        f3[d] *= w;
        f4[d] *= w;
      }

    if (eflag) edihedral = sw * V;

    if (newton_bond || i1 < nlocal) {
      f[i1][0] += f1[0];
      f[i1][1] += f1[1];
      f[i1][2] += f1[2];
    }
    if (newton_bond || i2 < nlocal) {
      f[i2][0] += f2[0];
      f[i2][1] += f2[1];
      f[i2][2] += f2[2];
    }
    if (newton_bond || i3 < nlocal) {
      f[i3][0] += f3[0];
      f[i3][1] += f3[1];
      f[i3][2] += f3[2];
    }
    if (newton_bond || i4 < nlocal) {
      f[i4][0] += f4[0];
      f[i4][1] += f4[1];
      f[i4][2] += f4[2];
    }

    // LAMMPS virial convention: vb1 = x1 - x2, vb2 = x3 - x2, vb3 = x4 - x3
    if (evflag)
      ev_tally(i1, i2, i3, i4, nlocal, newton_bond, edihedral, f1, f3, f4, -b1[0], -b1[1], -b1[2],
               b2[0], b2[1], b2[2], b3[0], b3[1], b3[2]);
  }
}

/* ---------------------------------------------------------------------- */

void DihedralFAM::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  FAMEvery::dispatch(every, update->ntimestep, evflag,
                     [&](auto scaled, double w) { eval<decltype(scaled)::value>(eflag, w); });
}

/* ---------------------------------------------------------------------- */

void DihedralFAM::allocate()
{
  allocated = 1;
  const int np1 = atom->ndihedraltypes + 1;
  memory->create(k_t, np1, "dihedral:k_t");
  memory->create(setflag, np1, "dihedral:setflag");
  for (int i = 1; i < np1; i++) setflag[i] = 0;
}

/* ----------------------------------------------------------------------
   dihedral_style fam [every K] (fam_every.h)
------------------------------------------------------------------------- */

void DihedralFAM::settings(int narg, char **arg)
{
  every = FAMEvery::parse(lmp, "dihedral_style fam", narg, arg);
}

/* ----------------------------------------------------------------------
   dihedral_coeff T k_t
------------------------------------------------------------------------- */

void DihedralFAM::coeff(int narg, char **arg)
{
  if (narg != 2)
    error->all(FLERR,
               "Incorrect args for dihedral coefficients: dihedral_style fam expects 1 value "
               "(k_t) after the dihedral type, got {}",
               narg - 1);
  if (!allocated) allocate();

  int ilo, ihi;
  utils::bounds(FLERR, arg[0], 1, atom->ndihedraltypes, ilo, ihi, error);
  double k_one = utils::numeric(FLERR, arg[1], false, lmp);
  if (k_one < 0.0)
    error->all(FLERR, "Incorrect args for dihedral coefficients: dihedral_style fam k_t = {} < 0",
               k_one);

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    k_t[i] = k_one;
    setflag[i] = 1;
    count++;
  }
  if (count == 0)
    error->all(FLERR, "Incorrect args for dihedral coefficients: dihedral_style fam: no types");
}

/* ---------------------------------------------------------------------- */

void DihedralFAM::init()
{
  if (atom->ndihedraltypes) {
    if (!allocated)
      error->all(FLERR,
                 "Dihedral coeffs for dihedral_style fam are not set (need dihedral_coeff T k_t)");
    for (int i = 1; i <= atom->ndihedraltypes; i++)
      if (setflag[i] == 0)
        error->all(FLERR, "Dihedral coeffs for dihedral_style fam are not set for dihedral type {}",
                   i);
  }
  Dihedral::init();
}

/* ---------------------------------------------------------------------- */

void DihedralFAM::init_style()
{
  fixref = FixFAMReference::get_instance(lmp);
  FAMEvery::check_integrator(lmp, "dihedral_style fam", every);
}

/* ---------------------------------------------------------------------- */

void DihedralFAM::write_restart(FILE *fp)
{
  write_restart_settings(fp);
  fwrite(&k_t[1], sizeof(double), atom->ndihedraltypes, fp);
}

/* ---------------------------------------------------------------------- */

void DihedralFAM::read_restart(FILE *fp)
{
  allocate();
  read_restart_settings(fp);
  if (comm->me == 0)
    utils::sfread(FLERR, &k_t[1], sizeof(double), atom->ndihedraltypes, fp, nullptr, error);
  MPI_Bcast(&k_t[1], atom->ndihedraltypes, MPI_DOUBLE, 0, world);
  for (int i = 1; i <= atom->ndihedraltypes; i++) setflag[i] = 1;
}

/* ----------------------------------------------------------------------
   the style settings (every K) in restart files
------------------------------------------------------------------------- */

void DihedralFAM::write_restart_settings(FILE *fp)
{
  FAMEvery::write_restart(fp, every);
}

void DihedralFAM::read_restart_settings(FILE *fp)
{
  FAMEvery::read_restart(lmp, fp, every);
}

/* ---------------------------------------------------------------------- */

void DihedralFAM::write_data(FILE *fp)
{
  for (int i = 1; i <= atom->ndihedraltypes; i++) fprintf(fp, "%d %.15g\n", i, k_t[i]);
}

/* ---------------------------------------------------------------------- */

void *DihedralFAM::extract(const char *str, int &dim)
{
  dim = 1;
  if (strcmp(str, "k_t") == 0) return (void *) k_t;
  return nullptr;
}
