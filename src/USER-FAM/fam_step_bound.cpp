/* ----------------------------------------------------------------------
   FAM for LAMMPS: the Gershgorin bound of the bond network (see
   fam_step_bound.h).
------------------------------------------------------------------------- */

#include "fam_step_bound.h"

#include "angle.h"
#include "atom.h"
#include "bond.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "force.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"

#include <cmath>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

FAMStepBound::FAMStepBound(LAMMPS *lmp) :
    Pointers(lmp), ks(nullptr), r0(nullptr), kub(nullptr), nmax(0), row(nullptr)
{
}

FAMStepBound::~FAMStepBound()
{
  memory->destroy(row);
}

/* ---------------------------------------------------------------------- */

void FAMStepBound::init(const char *who, bool lenient)
{
  if (!force->bond || !utils::strmatch(force->bond_style, "^fam"))
    error->all(FLERR, "{} requires bond_style fam", who);
  int dim = 0;
  ks = static_cast<double *>(force->bond->extract("k_s", dim));
  r0 = static_cast<double *>(force->bond->extract("r0", dim));
  if (!ks || !r0) error->all(FLERR, "{}: bond_style fam exposes no k_s/r0", who);
  kub = nullptr;
  if (force->angle && utils::strmatch(force->angle_style, "^fam"))
    kub = static_cast<double *>(force->angle->extract("k_ub", dim));
  else if (force->angle && atom->nangletypes > 0 && !lenient)
    error->all(FLERR, "{} requires angle_style fam (or no angle style)", who);
}

/* ---------------------------------------------------------------------- */

double FAMStepBound::omega(int groupbit, const int *iswall, Fix *commfix,
                           const std::vector<int> *only, bool verify)
{
  const int nlocal = atom->nlocal;
  if (atom->nmax > nmax) {
    nmax = atom->nmax;
    memory->destroy(row);
    memory->create(row, nmax, "fam:step_bound_row");
  }
  const int *mask = atom->mask;
  const int *type = atom->type;
  auto moving = [&](int i) { return (mask[i] & groupbit) && !(iswall && iswall[type[i]]); };

  double local = 0.0;
  if (only) {
    if ((int) mark.size() < nlocal) mark.resize(nlocal, 0);
    for (int i : *only) mark[i] = 1;
    sum_rows(groupbit, iswall, commfix, only);
    for (int i : *only) {
      if (moving(i) && row[i] > local) local = row[i];
      mark[i] = 0;
    }
    if (verify) {
      // the same rows from the full pass: the restricted one sums the same springs of these
      // atoms in the same order
      std::vector<double> part;
      for (int i : *only) part.push_back(row[i]);
      sum_rows(groupbit, iswall, commfix, nullptr);
      int bad = -1;
      for (size_t q = 0; q < only->size() && bad < 0; q++) {
        const int i = (*only)[q];
        if (fabs(part[q] - row[i]) > 1e-12 * fabs(row[i])) bad = i;
      }
      if (bad >= 0)
        error->one(FLERR,
                   "Fix fam/topology listcheck: the step bound's row of atom {} from the "
                   "touched atoms differs from the full pass on step {}",
                   atom->tag[bad], update->ntimestep);
    }
  } else {
    sum_rows(groupbit, iswall, commfix, nullptr);
    for (int i = 0; i < nlocal; i++)
      if (moving(i) && row[i] > local) local = row[i];
  }
  double all = 0.0;
  MPI_Allreduce(&local, &all, 1, MPI_DOUBLE, MPI_MAX, world);
  return sqrt(all);
}

/* ----------------------------------------------------------------------
   the row sums; only: complete for its (marked) atoms and for all ghosts
   (whose sums reach the owners by reverse communication), other local
   rows partial.  Collective (reverse communication with newton_bond on)
------------------------------------------------------------------------- */

void FAMStepBound::sum_rows(int groupbit, const int *iswall, Fix *commfix,
                            const std::vector<int> *only)
{
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  if (only) {
    for (int i : *only) row[i] = 0.0;
    for (int i = nlocal; i < nall; i++) row[i] = 0.0;
  } else {
    for (int i = 0; i < nall; i++) row[i] = 0.0;
  }
  const char *mk = only ? mark.data() : nullptr;
  // a spring is summed if it can reach a complete row
  auto wanted = [&](int i, int j) {
    return !mk || i >= nlocal || j >= nlocal || mk[i] || mk[j];
  };

  double **x = atom->x;
  const int *mask = atom->mask;
  const int *type = atom->type;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int newton_bond = force->newton_bond;
  auto m_of = [&](int i) { return rmass ? rmass[i] : mass[type[i]]; };
  auto moving = [&](int i) { return (mask[i] & groupbit) && !(iswall && iswall[type[i]]); };

  // one spring of stiffness k between i and j: its Hessian block has norm k on the
  // diagonal of both rows and k / sqrt(m_i m_j) off the diagonal when both atoms move
  auto spring = [&](int i, int j, double k) {
    const bool gi = moving(i), gj = moving(j);
    const double mi = m_of(i), mj = m_of(j);
    const double off = (gi && gj) ? k / sqrt(mi * mj) : 0.0;
    if (gi && (newton_bond || i < nlocal)) row[i] += k / mi + off;
    if (gj && (newton_bond || j < nlocal)) row[j] += k / mj + off;
  };

  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  for (int n = 0; n < nbondlist; n++) {
    const int i1 = bondlist[n][0], i2 = bondlist[n][1], t = bondlist[n][2];
    if (t <= 0 || !wanted(i1, i2)) continue;
    // Hessian of 1/2 k (r - r0)^2: k n n^T + k (1 - r0/r) (1 - n n^T), norm k max(1, |1 - r0/r|)
    const double dx = x[i1][0] - x[i2][0], dy = x[i1][1] - x[i2][1], dz = x[i1][2] - x[i2][2];
    const double r = sqrt(dx * dx + dy * dy + dz * dz);
    const double g = r > 0.0 ? fabs(1.0 - r0[t] / r) : 1.0;
    spring(i1, i2, ks[t] * (g > 1.0 ? g : 1.0));
  }
  if (kub) {
    int **anglelist = neighbor->anglelist;
    const int nanglelist = neighbor->nanglelist;
    for (int n = 0; n < nanglelist; n++) {
      const int t = anglelist[n][3];
      if (t <= 0 || kub[t] == 0.0 || !wanted(anglelist[n][0], anglelist[n][2])) continue;
      spring(anglelist[n][0], anglelist[n][2], kub[t]);
    }
  }
  if (newton_bond) comm->reverse_comm(commfix);
}

int FAMStepBound::pack_reverse(int n, int first, double *buf)
{
  for (int i = 0; i < n; i++) buf[i] = row[first + i];
  return n;
}

void FAMStepBound::unpack_reverse(int n, int *list, double *buf)
{
  for (int i = 0; i < n; i++) row[list[i]] += buf[i];
}

double FAMStepBound::memory_usage() const
{
  return (double) nmax * sizeof(double);
}
