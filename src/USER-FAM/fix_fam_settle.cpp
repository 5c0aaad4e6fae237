/* ----------------------------------------------------------------------
   FAM for LAMMPS: fix fam/settle.  See fix_fam_settle.h and
   docs/styles/fix_fam_settle.md.
------------------------------------------------------------------------- */

#include "fix_fam_settle.h"

#include "fam_separation.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "group.h"
#include "modify.h"
#include "region.h"
#include "timer.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <vector>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
constexpr int NVECTOR = 14;
// a window is complete when its length reaches the setting within round-off
constexpr double WINDOW_ROUNDOFF = 1.0e-12;
}    // namespace

/* ---------------------------------------------------------------------- */

FixFAMSettle::FixFAMSettle(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), topo(nullptr), damp(nullptr), approach(nullptr), wall(nullptr),
    speed(-1.0), ufloor(0.0), check_time(-1.0), window(-1.0), vrest(-1.0), etol(-1.0),
    tmin(0.0), tmax(-1.0), contact(0.0), wall_z(0.0), separated(0), separation(nullptr), started(0), tstart(0.0), mass(0.0), natoms0(0),
    uend(0.0), vmax(0.0), emax(0.0), ke(0.0), next_check(0), events_seen(0), changed(0),
    t_change(0.0), t_window(0.0), d_window(0.0), d_last(0.0), v_last(0.0), t_stop(0.0), nchecks(0),
    reason(RUNNING), forced(0)
{
  if (narg < 5) utils::missing_cmd_args(FLERR, "fix fam/settle", error);
  topo_id = arg[3];
  damp_id = arg[4];

  auto positive = [&](const char *key, const char *text, bool zero_ok) {
    double v = utils::numeric(FLERR, text, false, lmp);
    if (!std::isfinite(v) || v < 0.0 || (!zero_ok && v == 0.0))
      error->all(FLERR, "Illegal fix fam/settle {} {}: must be {} 0", key, text,
                 zero_ok ? ">=" : ">");
    return v;
  };
  int iarg = 5;
  while (iarg < narg) {
    const char *key = arg[iarg];
    if (iarg + 1 >= narg) utils::missing_cmd_args(FLERR, std::string("fix fam/settle ") + key, error);
    const char *val = arg[iarg + 1];
    if (strcmp(key, "speed") == 0) {
      speed = positive(key, val, false);
    } else if (strcmp(key, "ufloor") == 0) {
      ufloor = positive(key, val, true);
    } else if (strcmp(key, "check") == 0) {
      check_time = positive(key, val, false);
    } else if (strcmp(key, "window") == 0) {
      window = positive(key, val, false);
    } else if (strcmp(key, "vrest") == 0) {
      vrest = positive(key, val, false);
    } else if (strcmp(key, "etol") == 0) {
      etol = positive(key, val, false);
    } else if (strcmp(key, "tmin") == 0) {
      tmin = positive(key, val, true);
    } else if (strcmp(key, "tmax") == 0) {
      tmax = positive(key, val, false);
    } else if (strcmp(key, "contact") == 0) {
      contact = positive(key, val, true);
    } else if (strcmp(key, "separated") == 0) {
      separated = utils::logical(FLERR, val, false, lmp);
    } else if (strcmp(key, "approach") == 0) {
      approach_id = val;
    } else if (strcmp(key, "wall") == 0) {
      if (iarg + 2 >= narg) utils::missing_cmd_args(FLERR, "fix fam/settle wall", error);
      wall_z = utils::numeric(FLERR, val, false, lmp);
      wall_id = arg[iarg + 2];
      iarg++;
    } else {
      error->all(FLERR, "Illegal fix fam/settle command: unknown keyword {}", key);
    }
    iarg += 2;
  }
  // "approach none": free fragments without a wall (a collision): no approach test (c)
  if (approach_id == "none" && vrest < 0.0) vrest = 0.0;
  const std::pair<const char *, double> required[] = {{"speed", speed},   {"check", check_time},
                                                      {"window", window}, {"vrest", vrest},
                                                      {"etol", etol},     {"tmax", tmax}};
  for (const auto &r : required)
    if (r.second < 0.0)
      error->all(FLERR, "Illegal fix fam/settle command: keyword {} is required", r.first);
  if (tmin >= tmax)
    error->all(FLERR, "Illegal fix fam/settle command: tmin {} must be below tmax {}", tmin, tmax);

  vector_flag = 1;
  size_vector = NVECTOR;
  global_freq = 1;
  extvector = 0;
  nevery = 1;    // the event counter is read every step; the test runs every check interval
}

/* ---------------------------------------------------------------------- */

FixFAMSettle::~FixFAMSettle()
{
  delete separation;
}

/* ---------------------------------------------------------------------- */

int FixFAMSettle::setmask()
{
  int mask = 0;
  mask |= END_OF_STEP;
  mask |= POST_RUN;
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixFAMSettle::init()
{
  topo = modify->get_fix_by_id(topo_id);
  if (!topo) error->all(FLERR, "Fix fam/settle: no fix with ID {} (give the fam/topology fix)", topo_id);
  if (strcmp(topo->style, "fam/topology") != 0)
    error->all(FLERR, "Fix fam/settle: fix {} is {}, not fam/topology", topo_id, topo->style);
  damp = modify->get_fix_by_id(damp_id);
  if (!damp) error->all(FLERR, "Fix fam/settle: no fix with ID {} (give the fam/damping fix)", damp_id);
  if (strcmp(damp->style, "fam/damping") != 0)
    error->all(FLERR, "Fix fam/settle: fix {} is {}, not fam/damping", damp_id, damp->style);
  approach = nullptr;
  if (!approach_id.empty() && approach_id != "none") {
    approach = domain->get_region_by_id(approach_id);
    if (!approach) error->all(FLERR, "Fix fam/settle approach: region {} does not exist", approach_id);
  }
  wall = nullptr;
  if (!wall_id.empty()) {
    wall = domain->get_region_by_id(wall_id);
    if (!wall) error->all(FLERR, "Fix fam/settle wall: region {} does not exist", wall_id);
  }
  if (update->whichflag == 2)
    error->all(FLERR, "Fix fam/settle cannot be used with minimize (it ends dynamics runs)");
  if (separated) {
    if (!separation) separation = new FAMSeparation(lmp);
    separation->init("Fix fam/settle");
  }
}

/* ---------------------------------------------------------------------- */

void FixFAMSettle::setup(int)
{
  if (started) return;    // one criterion over all runs; the first set-up is its start
  started = 1;
  tstart = update->atime + (update->ntimestep - update->atimestep) * update->dt;
  mass = group->mass(igroup);
  natoms0 = group->count(igroup);
  if (natoms0 == 0) error->all(FLERR, "Fix fam/settle: group {} has no atoms", group->names[igroup]);
  uend = speed > ufloor ? speed : ufloor;
  vmax = vrest * uend;
  ke = 0.5 * mass * speed * speed;
  emax = etol * 0.5 * mass * uend * uend;
  events_seen = event_count();
  changed = 0;
  t_change = 0.0;
  t_window = 0.0;
  d_window = damp->compute_scalar();
  next_check = update->ntimestep + check_interval();
}

/* ---------------------------------------------------------------------- */

void FixFAMSettle::end_of_step()
{
  if (reason != RUNNING) return;
  if (wall) note_crossings();
  const bigint ev = event_count();
  if (ev != events_seen) {
    events_seen = ev;
    changed = 1;
    t_change = now();
  }
  if (update->ntimestep < next_check) return;

  nchecks++;
  const double t = now();
  v_last = approach_speed_and_guards();
  const double dissipated = damp->compute_scalar();
  if (changed) {    // (a): the window restarts at the first check after a topology change
    changed = 0;
    t_window = t;
    d_window = dissipated;
  }
  if (t >= contact + tmax) {
    stop(TMAX);
  } else if (separated && t >= contact + tmin && separation->proven(groupbit)) {
    stop(SEPARATED);
  } else if (t - t_window >= window * (1.0 - WINDOW_ROUNDOFF)) {
    d_last = dissipated - d_window;
    if (t >= contact + tmin && d_last <= emax && v_last <= vmax) {
      stop(SETTLED);
    } else {
      t_window = t;
      d_window = dissipated;
    }
  }
  next_check = update->ntimestep + check_interval();
}

/* ---------------------------------------------------------------------- */

void FixFAMSettle::post_run()
{
  // like fix halt ... error continue: later runs (run 0 for the outputs) are not cut short
  if (forced) timer->reset_timeout();
  forced = 0;
}

/* ----------------------------------------------------------------------
   1 settled (0/1: criterion met), 2 reason (0 running, 1 settled, 2 tmax,
   3 separated), 3 time since
   the start, 4 time after contact, 5 time of the last topology change,
   6 start of the current window, 7 dissipation of the last closed window,
   8 largest approach speed at the last check, 9 U = max(speed, ufloor),
   10 speed threshold vrest U, 11 energy threshold etol 1/2 M U^2,
   12 1/2 M speed^2, 13 number of checks, 14 why the last separation test
   failed (FAMSeparation::last_failure(); 0 proven, -1 no test)
------------------------------------------------------------------------- */

double FixFAMSettle::compute_vector(int n)
{
  const double t = started ? (reason == RUNNING ? now() : t_stop) : 0.0;
  switch (n) {
    case 0: return (reason == SETTLED || reason == SEPARATED) ? 1.0 : 0.0;
    case 1: return reason;
    case 2: return t;
    case 3: return t - contact;
    case 4: return t_change;
    case 5: return t_window;
    case 6: return d_last;
    case 7: return v_last;
    case 8: return uend;
    case 9: return vmax;
    case 10: return emax;
    case 11: return ke;
    case 12: return static_cast<double>(nchecks);
    case 13: return separation ? separation->last_failure() : -1.0;
    default: return 0.0;
  }
}

/* ---------------------------------------------------------------------- */

double FixFAMSettle::now() const
{
  return update->atime + (update->ntimestep - update->atimestep) * update->dt - tstart;
}

bigint FixFAMSettle::event_count() const
{
  // fam/topology's vector: (1) bonds broken, (2) bonds formed; global, the same on all ranks
  return static_cast<bigint>(topo->compute_vector(0)) + static_cast<bigint>(topo->compute_vector(1));
}

bigint FixFAMSettle::check_interval() const
{
  // whole steps of the current dt (fix fam/timestep may change it)
  const bigint n = static_cast<bigint>(std::lround(check_time / update->dt));
  return n > 1 ? n : 1;
}

/* ----------------------------------------------------------------------
   largest approach speed max(0, -v_z) over the group (inside the approach
   region); stops with an error for a lost atom or an atom that passed
   through the wall (classify_crossings); non-finite positions and
   velocities are fix fam/topology's guard
------------------------------------------------------------------------- */

double FixFAMSettle::approach_speed_and_guards()
{
  double **x = atom->x;
  double **v = atom->v;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  if (approach) approach->prematch();
  // local: the largest approach speed ("approach none": no approach test without a wall)
  const bool test_approach = approach_id != "none";
  double mine = 0.0;
  bigint count = 0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    count++;
    if (!test_approach) continue;
    const double *xi = x[i], *vi = v[i];
    if (vi[2] < 0.0 && (!approach || approach->match(xi[0], xi[1], xi[2])))
      mine = std::max(mine, -vi[2]);
  }
  double fastest = 0.0;
  MPI_Allreduce(&mine, &fastest, 1, MPI_DOUBLE, MPI_MAX, world);
  bigint total = 0;
  MPI_Allreduce(&count, &total, 1, MPI_LMP_BIGINT, MPI_SUM, world);

  const bigint step = update->ntimestep;
  if (total != natoms0)
    error->all(FLERR,
               "Fix fam/settle: group {} has {} atoms at step {} instead of {}: atoms were lost "
               "(an atom moved farther than the communication cutoff in one step: the step is "
               "too long for the impact speed or the forces; lower the step)",
               group->names[igroup], total, step, natoms0);
  if (wall) classify_crossings();
  return fastest;
}

/* ---------------------------------------------------------------------- */

void FixFAMSettle::stop(int why)
{
  reason = why;
  t_stop = now();
  timer->force_timeout();
  forced = 1;
  if (comm->me == 0) {
    if (why == SETTLED)
      utils::logmesg(lmp,
                     "Fix fam/settle {}: settled at step {}, t = {:.8g} ({:.8g} after contact; "
                     "last topology change at {:.8g})\n",
                     id, update->ntimestep, t_stop, t_stop - contact, t_change);
    else if (why == SEPARATED)
      utils::logmesg(lmp,
                     "Fix fam/settle {}: separated at step {}, t = {:.8g} ({:.8g} after contact; "
                     "last topology change at {:.8g}): singlets and free dimers that can no "
                     "longer meet each other or the wall\n",
                     id, update->ntimestep, t_stop, t_stop - contact, t_change);
    else
      error->warning(FLERR,
                     "Fix fam/settle {}: tmax reached at step {}, t = {:.8g} after contact, "
                     "before the group settled",
                     id, update->ntimestep, t_stop - contact);
  }
}

/* ----------------------------------------------------------------------
   every step: atoms of the group that are below the wall plane for the
   first time, with the step and whether they are inside the wall region
   there (passed through the wall) or not (went around its edge)
------------------------------------------------------------------------- */

void FixFAMSettle::note_crossings()
{
  double **x = atom->x;
  int *mask = atom->mask;
  tagint *tag = atom->tag;
  const int n = (igroup == atom->firstgroup) ? atom->nfirst : atom->nlocal;
  bool prematched = false;
  for (int i = 0; i < n; i++) {
    if (!(mask[i] & groupbit) || !(x[i][2] < wall_z)) continue;
    if (crossed.count(tag[i]) || pending.count(tag[i])) continue;
    if (!prematched) {
      wall->prematch();
      prematched = true;
    }
    pending[tag[i]] = {update->ntimestep, wall->match(x[i][0], x[i][1], x[i][2]) ? 1 : 0};
  }
}

/* ----------------------------------------------------------------------
   at a test: gather the first crossings of all ranks (the earliest per
   atom wins, inside the region on a tie); one inside the region stops
   the run with an error
------------------------------------------------------------------------- */

void FixFAMSettle::classify_crossings()
{
  int nmine = static_cast<int>(pending.size());
  int ntotal = 0;
  MPI_Allreduce(&nmine, &ntotal, 1, MPI_INT, MPI_SUM, world);
  if (ntotal == 0) return;
  std::vector<double> mine;
  for (const auto &p : pending) {
    mine.push_back(static_cast<double>(p.first));
    mine.push_back(static_cast<double>(p.second.first));
    mine.push_back(p.second.second);
  }
  pending.clear();
  const int nprocs = comm->nprocs;
  std::vector<int> counts(nprocs), displs(nprocs);
  int len = static_cast<int>(mine.size());
  MPI_Allgather(&len, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
  int total = 0;
  for (int p = 0; p < nprocs; p++) {
    displs[p] = total;
    total += counts[p];
  }
  std::vector<double> all(total);
  MPI_Allgatherv(mine.data(), len, MPI_DOUBLE, all.data(), counts.data(), displs.data(),
                 MPI_DOUBLE, world);
  std::map<tagint, std::pair<bigint, int>> first;
  for (int k = 0; k + 2 < total; k += 3) {
    const auto t = static_cast<tagint>(all[k]);
    const auto st = static_cast<bigint>(all[k + 1]);
    const int in = static_cast<int>(all[k + 2]);
    auto it = first.find(t);
    if (it == first.end() || st < it->second.first || (st == it->second.first && in))
      first[t] = {st, in};
  }
  for (const auto &f : first) {
    if (crossed.count(f.first)) continue;
    crossed[f.first] = f.second.second;
    if (f.second.second)
      error->all(FLERR,
                 "Fix fam/settle: atom {} went below the wall plane z = {} inside the wall "
                 "region {} at step {}: it passed through the wall (tunnelling: the impact is "
                 "too fast for the time step; lower the step or the impact speed)",
                 f.first, wall_z, wall_id, f.second.first);
  }
}
