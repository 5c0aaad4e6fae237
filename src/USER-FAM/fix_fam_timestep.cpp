/* ----------------------------------------------------------------------
   FAM for LAMMPS: fix fam/timestep.  See fix_fam_timestep.h and
   docs/styles/fix_fam_timestep.md.
------------------------------------------------------------------------- */

#include "fix_fam_timestep.h"

#include "angle.h"
#include "atom.h"
#include "bond.h"
#include "comm.h"
#include "error.h"
#include "fix_fam_topology.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "output.h"
#include "pair.h"
#include "update.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

/* ---------------------------------------------------------------------- */

FixFAMTimestep::FixFAMTimestep(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), dtmax(0.0), every(0), topo(nullptr), last_events(-1), ks(nullptr),
    r0(nullptr), kub(nullptr), nmax(0), row(nullptr), omega(0.0), dtmin_used(0.0),
    dtmax_used(0.0), nchange(0)
{
  if (narg < 4) utils::missing_cmd_args(FLERR, "fix fam/timestep", error);
  omega_dt = utils::numeric(FLERR, arg[3], false, lmp);
  if (omega_dt <= 0.0 || omega_dt >= 2.0)
    error->all(FLERR,
               "Illegal fix fam/timestep omega_dt {}: must be in (0, 2) (velocity Verlet is "
               "unstable for omega dt >= 2)",
               omega_dt);
  int iarg = 4;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "max") == 0) {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix fam/timestep max", error);
      dtmax = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (dtmax <= 0.0) error->all(FLERR, "Illegal fix fam/timestep max {}: must be > 0", dtmax);
      iarg += 2;
    } else if (strcmp(arg[iarg], "every") == 0) {
      if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, "fix fam/timestep every", error);
      every = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      if (every < 0) error->all(FLERR, "Illegal fix fam/timestep every {}: must be >= 0", every);
      iarg += 2;
    } else {
      error->all(FLERR, "Illegal fix fam/timestep command: unknown keyword {}", arg[iarg]);
    }
  }

  scalar_flag = 1;
  vector_flag = 1;
  size_vector = 5;
  global_freq = 1;
  extscalar = 0;
  extvector = 0;
  comm_reverse = 1;
}

/* ---------------------------------------------------------------------- */

FixFAMTimestep::~FixFAMTimestep()
{
  memory->destroy(row);
}

/* ---------------------------------------------------------------------- */

int FixFAMTimestep::setmask()
{
  int mask = 0;
  mask |= END_OF_STEP;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixFAMTimestep::init()
{
  if (atom->molecular != Atom::MOLECULAR)
    error->all(FLERR, "Fix fam/timestep requires a molecular atom style (atom_style molecular)");
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix fam/timestep cannot be used with run_style respa");
  if (!force->bond || !utils::strmatch(force->bond_style, "^fam"))
    error->all(FLERR, "Fix fam/timestep requires bond_style fam");
  int dim = 0;
  ks = static_cast<double *>(force->bond->extract("k_s", dim));
  r0 = static_cast<double *>(force->bond->extract("r0", dim));
  if (!ks || !r0) error->all(FLERR, "Fix fam/timestep: bond_style fam exposes no k_s/r0");
  kub = nullptr;
  if (force->angle && utils::strmatch(force->angle_style, "^fam"))
    kub = static_cast<double *>(force->angle->extract("k_ub", dim));
  else if (force->angle && atom->nangletypes > 0)
    error->all(FLERR, "Fix fam/timestep requires angle_style fam (or no angle style)");

  auto topos = modify->get_fix_by_style("^fam/topology$");
  topo = topos.empty() ? nullptr : dynamic_cast<FixFAMTopology *>(topos.front());
}

/* ---------------------------------------------------------------------- */

void FixFAMTimestep::setup(int)
{
  evaluate();
}

/* ---------------------------------------------------------------------- */

void FixFAMTimestep::end_of_step()
{
  // fam/topology's counters are global (events are applied identically on every rank), so
  // every rank takes the same branch here and the collective calls of evaluate() match
  const bigint events = topo ? topo->event_count() : 0;
  if (events != last_events || (every > 0 && update->ntimestep % every == 0)) evaluate();
}

/* ----------------------------------------------------------------------
   the bound over the current bond and angle lists; sets the step
------------------------------------------------------------------------- */

void FixFAMTimestep::evaluate()
{
  last_events = topo ? topo->event_count() : 0;
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  if (atom->nmax > nmax) {
    nmax = atom->nmax;
    memory->destroy(row);
    memory->create(row, nmax, "fam/timestep:row");
  }
  for (int i = 0; i < nall; i++) row[i] = 0.0;

  double **x = atom->x;
  const int *mask = atom->mask;
  const int *type = atom->type;
  const double *rmass = atom->rmass;
  const double *mass = atom->mass;
  const int newton_bond = force->newton_bond;
  auto m_of = [&](int i) { return rmass ? rmass[i] : mass[type[i]]; };

  // one spring of stiffness k between i and j: its Hessian block has norm k on the
  // diagonal of both rows and k / sqrt(m_i m_j) off the diagonal when both atoms move
  auto spring = [&](int i, int j, double k) {
    const bool gi = mask[i] & groupbit, gj = mask[j] & groupbit;
    const double mi = m_of(i), mj = m_of(j);
    const double off = (gi && gj) ? k / sqrt(mi * mj) : 0.0;
    if (gi && (newton_bond || i < nlocal)) row[i] += k / mi + off;
    if (gj && (newton_bond || j < nlocal)) row[j] += k / mj + off;
  };

  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  for (int n = 0; n < nbondlist; n++) {
    const int i1 = bondlist[n][0], i2 = bondlist[n][1], t = bondlist[n][2];
    if (t <= 0) continue;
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
      if (t <= 0 || kub[t] == 0.0) continue;
      spring(anglelist[n][0], anglelist[n][2], kub[t]);
    }
  }
  if (newton_bond) comm->reverse_comm(this);

  double local = 0.0;
  for (int i = 0; i < nlocal; i++)
    if ((mask[i] & groupbit) && row[i] > local) local = row[i];
  double all = 0.0;
  MPI_Allreduce(&local, &all, 1, MPI_DOUBLE, MPI_MAX, world);
  omega = sqrt(all);

  // no spring on any moving atom: nothing limits the step but "max" (else keep the step)
  double dt = update->dt;
  if (omega > 0.0) dt = omega_dt / omega;
  if (dtmax > 0.0 && (omega == 0.0 || dt > dtmax)) dt = dtmax;
  apply(dt);
}

/* ----------------------------------------------------------------------
   set the step as fix dt/reset does (Input::timestep has the same calls)
------------------------------------------------------------------------- */

void FixFAMTimestep::apply(double dt)
{
  if (dtmin_used == 0.0 || dt < dtmin_used) dtmin_used = dt;
  if (dt > dtmax_used) dtmax_used = dt;
  if (dt == update->dt) return;
  nchange++;
  update->update_time();
  update->dt = dt;
  update->dt_default = 0;
  if (force->pair) force->pair->reset_dt();
  for (auto &ifix : modify->get_fix_list()) ifix->reset_dt();
  output->reset_dt();
}

/* ---------------------------------------------------------------------- */

double FixFAMTimestep::compute_scalar()
{
  return update->dt;
}

/* ----------------------------------------------------------------------
   1: current step, 2: omega_b, 3/4: smallest/largest step set so far,
   5: number of step changes
------------------------------------------------------------------------- */

double FixFAMTimestep::compute_vector(int n)
{
  if (n == 0) return update->dt;
  if (n == 1) return omega;
  if (n == 2) return dtmin_used;
  if (n == 3) return dtmax_used;
  return static_cast<double>(nchange);
}

/* ---------------------------------------------------------------------- */

int FixFAMTimestep::pack_reverse_comm(int n, int first, double *buf)
{
  for (int i = 0; i < n; i++) buf[i] = row[first + i];
  return n;
}

void FixFAMTimestep::unpack_reverse_comm(int n, int *list, double *buf)
{
  for (int i = 0; i < n; i++) row[list[i]] += buf[i];
}

/* ---------------------------------------------------------------------- */

double FixFAMTimestep::memory_usage()
{
  return (double) nmax * sizeof(double);
}
