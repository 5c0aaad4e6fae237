/* ----------------------------------------------------------------------
   FAM for LAMMPS: fix fam/topology (bond breaking and formation,
   regeneration of tees, torsions and inversions, special lists).
   See fix_fam_topology.h and docs/styles/fix_fam_topology.md.

   Owns: keyword parsing and the set-up checks, the event application
   (post_integrate: find, gather, sort, apply breaks then creations), the
   bond edits, the diff of stored against implied configurations with
   their reference values, the counts and restart.  The contact search is
   in fix_fam_topology_contacts.cpp, the partner graph and special lists in
   fix_fam_topology_graph.cpp, the topology list patch in
   fam_topology_lists.*, the configurations a bond graph implies in
   fam_configurations.h.

   Mirrors these LAMMPS internals (lammps wheel 2025.7.22 and LAMMPS
   4Feb2025; re-check them on an upgrade):
   - which special sections Special::build() stores for the special_bonds
     weights (build13/build14 in init(); the lists themselves are built in
     fix_fam_topology_graph.cpp);
   - the per-atom topology arrays and the storage rule (fam_kinds.h), and
     the global counts Atom::nbonds/nangles/ndihedrals/nimpropers that
     write_data and thermo read;
   - Fix::next_reneighbor with force_reneighbor (full rebuild after events).
------------------------------------------------------------------------- */

#include "fix_fam_topology.h"

#include "atom.h"
#include "bond.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fam_configurations.h"
#include "fam_event_log.h"
#include "fam_geometry.h"
#include "fam_kinds.h"
#include "fam_step_bound.h"
#include "fam_topology_lists.h"
#include "fix_fam_reference.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
using Conf = FixFAMTopology::Conf;

Conf make_conf(tagint a, tagint b, tagint c, tagint d, int type)
{
  Conf x;
  x.t = {a, b, c, d};
  x.type = type;
  return x;
}

void sort_unique(std::vector<Conf> &v)
{
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}
}    // namespace

/* ---------------------------------------------------------------------- */

FixFAMTopology::FixFAMTopology(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), bondtype_of(nullptr), iswall(nullptr), ycr(nullptr), r0(nullptr),
    ycr_max(0.0), build13(0), build14(0), list(nullptr), ref(nullptr), eventlog(nullptr),
    candcutsq(nullptr),
    checkgroup(-1), checkbit(0), maxhold(0), xhold(nullptr), ownsearch(0), cellsize(0.0),
    fullrebuild(-1), topology_only(0), listcheck(0), tlists(nullptr), stepbound(nullptr),
    step_check_pending(0), step_set_by_bound(0), contactcheck(1), maxpartner(0),
    npartner(nullptr), partner(nullptr), coord(nullptr), partners_valid(0), nbroken(0),
    nformed(0)
{
  MPI_Comm_rank(world, &me);
  MPI_Comm_size(world, &nprocs);

  if (narg < 4) utils::missing_cmd_args(FLERR, "fix fam/topology", error);
  nevery = utils::inumeric(FLERR, arg[3], false, lmp);
  if (nevery <= 0) error->all(FLERR, "Illegal fix fam/topology command: Nevery must be > 0");
  if (atom->molecular != Atom::MOLECULAR)
    error->all(FLERR, "Fix fam/topology requires a molecular atom style (atom_style molecular)");

  const int ntypes = atom->ntypes;
  breakflag = createflag = wallconfig = 1;
  angletype[0] = dihedraltype[0] = impropertype[0] = 1;
  angletype[1] = dihedraltype[1] = impropertype[1] = 2;
  bool user_bondtypes = false, user_walltypes = false;

  int iarg = 4;
  while (iarg < narg) {
    const std::string kw = arg[iarg];
    auto yesno = [&](int &flag) {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix fam/topology " + kw, error);
      flag = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    };
    auto pair2 = [&](int *v) {
      if (iarg + 3 > narg) utils::missing_cmd_args(FLERR, "fix fam/topology " + kw, error);
      v[0] = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      v[1] = utils::inumeric(FLERR, arg[iarg + 2], false, lmp);
      if (v[0] <= 0 || v[1] <= 0)
        error->all(FLERR, "Illegal fix fam/topology {} values: types must be > 0", kw);
      iarg += 3;
    };
    if (kw == "bondtypes") {
      if (iarg + 4 > narg) utils::missing_cmd_args(FLERR, "fix fam/topology bondtypes", error);
      if (!user_bondtypes) bondtype_args.clear();
      user_bondtypes = true;
      int it = utils::inumeric(FLERR, arg[iarg + 1], false, lmp);
      int jt = utils::inumeric(FLERR, arg[iarg + 2], false, lmp);
      int bt = utils::inumeric(FLERR, arg[iarg + 3], false, lmp);
      if (it < 1 || it > ntypes || jt < 1 || jt > ntypes)
        error->all(FLERR, "Illegal fix fam/topology bondtypes: atom type out of range 1-{}",
                   ntypes);
      if (bt < 1 || bt > atom->nbondtypes)
        error->all(FLERR, "Illegal fix fam/topology bondtypes: bond type {} out of range 1-{}",
                   bt, atom->nbondtypes);
      bondtype_args.push_back({it, jt, bt});
      iarg += 4;
    } else if (kw == "walltypes") {
      user_walltypes = true;
      walltype_args = parse_walltypes(lmp, "fix fam/topology", narg, arg, iarg);
    } else if (kw == "wallconfig") {
      yesno(wallconfig);
    } else if (kw == "break") {
      yesno(breakflag);
    } else if (kw == "create") {
      yesno(createflag);
    } else if (kw == "listcheck") {
      yesno(listcheck);
    } else if (kw == "contactcheck") {
      yesno(contactcheck);
    } else if (kw == "fullrebuild") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix fam/topology fullrebuild", error);
      fullrebuild = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (kw == "neighcheck") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix fam/topology neighcheck", error);
      checkgroup = group->find(arg[iarg + 1]);
      if (checkgroup < 0)
        error->all(FLERR, "Fix fam/topology neighcheck: group {} does not exist", arg[iarg + 1]);
      checkbit = group->bitmask[checkgroup];
      iarg += 2;
    } else if (kw == "events") {
      if (iarg + 2 > narg) utils::missing_cmd_args(FLERR, "fix fam/topology events", error);
      delete eventlog;
      eventlog = new FAMEventLog(lmp, arg[iarg + 1], std::string("fix ") + id + " fam/topology");
      iarg += 2;
    } else if (kw == "angletypes") {
      pair2(angletype);
    } else if (kw == "dihedraltypes") {
      pair2(dihedraltype);
    } else if (kw == "impropertypes") {
      pair2(impropertype);
    } else {
      error->all(FLERR, "Illegal fix fam/topology command: unknown keyword {}", kw);
    }
  }

  // defaults of the project's data layout: type 1 aggregate, 2 wall;
  // bond type 1 aggregate-aggregate, 2 aggregate-wall
  if (!user_bondtypes) {
    bondtype_args.push_back({1, 1, 1});
    if (ntypes >= 2 && atom->nbondtypes >= 2) bondtype_args.push_back({1, 2, 2});
  }
  if (!user_walltypes && ntypes >= 2) walltype_args.push_back(2);

  memory->create(bondtype_of, ntypes + 1, ntypes + 1, "fam/topology:bondtype_of");
  memory->create(iswall, ntypes + 1, "fam/topology:iswall");
  memory->create(candcutsq, ntypes + 1, ntypes + 1, "fam/topology:candcutsq");
  for (int i = 0; i <= ntypes; i++) {
    iswall[i] = 0;
    for (int j = 0; j <= ntypes; j++) bondtype_of[i][j] = 0;
  }
  for (auto &b : bondtype_args) {
    if (b[0] > ntypes || b[1] > ntypes || b[2] > atom->nbondtypes)
      error->all(FLERR, "Fix fam/topology: default bondtypes {} {} -> {} do not fit this system",
                 b[0], b[1], b[2]);
    bondtype_of[b[0]][b[1]] = bondtype_of[b[1]][b[0]] = b[2];
  }
  for (int t : walltype_args) iswall[t] = 1;

  // outputs
  vector_flag = 1;
  size_vector = 8;
  global_freq = 1;
  extvector = 0;
  peratom_flag = 1;
  size_peratom_cols = 0;
  peratom_freq = 1;
  restart_global = 1;
  force_reneighbor = 1;
  next_reneighbor = -1;
  for (double &v : outvec) v = 0.0;
  setup_logged = 0;

  maxpartner = MAX(1, atom->maxspecial);
  comm_forward = 1 + maxpartner;
  comm_reverse = 1;    // the step bound's row sums (newton_bond on)
  maxexchange = 2 + maxpartner;
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  for (int i = 0; i < atom->nmax; i++) set_arrays(i);
}

/* ---------------------------------------------------------------------- */

FixFAMTopology::~FixFAMTopology()
{
  if (modify->get_fix_by_id(id)) atom->delete_callback(id, Atom::GROW);
  delete eventlog;
  memory->destroy(bondtype_of);
  memory->destroy(iswall);
  memory->destroy(candcutsq);
  memory->destroy(xhold);
  memory->destroy(npartner);
  memory->destroy(partner);
  memory->destroy(coord);
  delete tlists;
  delete stepbound;
}

/* ----------------------------------------------------------------------
   the atom types after keyword walltypes at arg[iarg] (iarg: moved past
   them); style names the command in the errors
------------------------------------------------------------------------- */

std::vector<int> FixFAMTopology::parse_walltypes(LAMMPS *lmp, const char *style, int narg,
                                                 char **arg, int &iarg)
{
  std::vector<int> types;
  const int ntypes = lmp->atom->ntypes;
  iarg++;
  while (iarg < narg && utils::is_integer(arg[iarg])) {
    int t = utils::inumeric(FLERR, arg[iarg], false, lmp);
    if (t < 1 || t > ntypes)
      lmp->error->all(FLERR, "Illegal {} walltypes: atom type {} out of range 1-{}", style, t,
                      ntypes);
    types.push_back(t);
    iarg++;
  }
  return types;
}

/* ----------------------------------------------------------------------
   the fix fam/topology of this run, for a fix that reads its settings
   (wall types, event count); who names the caller in the errors
------------------------------------------------------------------------- */

FixFAMTopology *FixFAMTopology::find(LAMMPS *lmp, const char *who)
{
  auto fixes = lmp->modify->get_fix_by_style("^fam/topology$");
  if (fixes.empty())
    lmp->error->all(FLERR,
                    "{} requires fix fam/topology (it declares the wall atom types, keyword "
                    "walltypes, and keeps the bonds); define it before the run",
                    who);
  if (fixes.size() > 1)
    lmp->error->all(FLERR, "{}: more than one fix fam/topology; use one for all bonds", who);
  return dynamic_cast<FixFAMTopology *>(fixes[0]);
}

/* ---------------------------------------------------------------------- */

int FixFAMTopology::setmask()
{
  int mask = 0;
  mask |= POST_INTEGRATE;
  mask |= PRE_NEIGHBOR;    // only so that setup_pre_neighbor() is called
  mask |= POST_NEIGHBOR;   // contact candidates after every neighbor build
  return mask;
}

/* ---------------------------------------------------------------------- */

void FixFAMTopology::post_constructor()
{
  ref = FixFAMReference::get_instance(lmp);
}

/* ---------------------------------------------------------------------- */

void FixFAMTopology::init()
{
  ref = FixFAMReference::get_instance(lmp);

  // bond style fam provides y_cr and r0 per bond type

  if (!force->bond || !force->bond_style || strcmp(force->bond_style, "fam") != 0)
    error->all(FLERR, "Fix fam/topology requires bond_style fam");
  int dim = -1;
  ycr = static_cast<double *>(force->bond->extract("y_cr", dim));
  if (!ycr || dim != 1) error->all(FLERR, "Fix fam/topology: bond_style fam provides no y_cr");
  dim = -1;
  r0 = static_cast<double *>(force->bond->extract("r0", dim));
  if (!r0 || dim != 1) error->all(FLERR, "Fix fam/topology: bond_style fam provides no r0");
  ycr_max = 0.0;
  for (int t = 1; t <= atom->nbondtypes; t++) ycr_max = MAX(ycr_max, ycr[t]);
  if (!stepbound) stepbound = new FAMStepBound(lmp);
  stepbound->init("Fix fam/topology", true);
  // with fix fam/timestep the step follows the same bound (omega_dt < 2): no own check
  step_set_by_bound = !modify->get_fix_by_style("^fam/timestep$").empty();

  if (!atom->num_bond || !atom->num_angle || !atom->num_dihedral || !atom->num_improper)
    error->all(FLERR,
               "Fix fam/topology requires an atom style with bonds, angles, dihedrals and "
               "impropers (atom_style molecular)");

  for (int k = 0; k < 2; k++) {
    const bool used = (k == 0) || (wallconfig && !walltype_args.empty());
    if (!used) continue;
    if (angletype[k] > atom->nangletypes)
      error->all(FLERR,
                 "Fix fam/topology: angle type {} out of range 1-{}; declare the angle types in "
                 "the data file or use the angletypes keyword",
                 angletype[k], atom->nangletypes);
    if (dihedraltype[k] > atom->ndihedraltypes)
      error->all(FLERR,
                 "Fix fam/topology: dihedral type {} out of range 1-{}; declare the dihedral "
                 "types in the data file or use the dihedraltypes keyword",
                 dihedraltype[k], atom->ndihedraltypes);
    if (impropertype[k] > atom->nimpropertypes)
      error->all(FLERR,
                 "Fix fam/topology: improper type {} out of range 1-{}; declare the improper "
                 "types in the data file or use the impropertypes keyword",
                 impropertype[k], atom->nimpropertypes);
  }

  // special list: mirror what Special::build() stores for these weights

  if (force->special_angle || force->special_dihedral)
    error->all(FLERR, "Fix fam/topology does not support special_bonds angle/dihedral yes");
  if (force->special_lj[1] != 0.0 || force->special_coul[1] != 0.0)
    error->all(FLERR,
               "Fix fam/topology requires special_bonds with 1-2 weights 0 (bonded pairs are "
               "excluded from pair lists), e.g. special_bonds lj 0 1 1");
  const bool w13 = force->special_lj[2] == 1.0 && force->special_coul[2] == 1.0;
  const bool w14 = force->special_lj[3] == 1.0 && force->special_coul[3] == 1.0;
  build13 = !(w13 && w14);
  build14 = build13 && !w14;

  init_contacts();    // the contact search bond creation needs (fix_fam_topology_contacts.cpp)
  // the pair lists feed only the contact candidates when the pair style computes nothing
  // (or there is none); then an event step rebuilds the topology lists alone (the
  // candidates are patched)
  const bool pair_zero = !force->pair || force->pair_match("zero", 1) == force->pair;
  if (fullrebuild == 0 && !pair_zero)
    error->all(FLERR, "Fix fam/topology fullrebuild no requires pair_style zero or none (other "
                      "pair styles read the special bits of the pair list, refreshed only by a "
                      "full rebuild)");
  topology_only = (fullrebuild == 0) || (fullrebuild < 0 && pair_zero);


  // ghost atoms must reach 3 bonds (torsions with newton_bond off, 1-4 specials)

  double cutpair = force->pair ? force->pair->cutforce + neighbor->skin : 0.0;
  double cutghost = MAX(comm->cutghostuser, cutpair);
  double need = 3.0 * ycr_max + neighbor->skin;
  if (cutghost < need * (1.0 - 1.0e-10))    // tolerate a cutoff printed with %.15g
    error->all(FLERR,
               "Fix fam/topology needs ghost atoms within 3 bond lengths: communication cutoff "
               "{:.8g} < 3*y_cr + skin = {:.8g}; use comm_modify cutoff {:.8g}",
               cutghost, need, need);

  // partner-list capacity follows the special-list capacity

  int want = MAX(1, atom->maxspecial);
  if (want != maxpartner) {
    memory->destroy(partner);
    maxpartner = want;
    memory->create(partner, atom->nmax, maxpartner, "fam/topology:partner");
    for (int i = 0; i < atom->nmax; i++) npartner[i] = 0;
    partners_valid = 0;
    comm_forward = 1 + maxpartner;
    maxexchange = 2 + maxpartner;
  }
}

/* ---------------------------------------------------------------------- */

void FixFAMTopology::init_list(int, NeighList *ptr)
{
  list = ptr;
}

/* ----------------------------------------------------------------------
   before the first neighbor build of a run: rebuild the bond graph from the
   bonds and normalise the stored topology to what the graph implies
------------------------------------------------------------------------- */

void FixFAMTopology::setup_pre_neighbor()
{
  build_partners();
  comm->forward_comm(this);
  bigint added[FAMKinds::NCONF], removed[FAMKinds::NCONF];
  regenerate(added, removed);
  rebuild_special();
  recount();
  partners_valid = 1;

  bigint all_added[FAMKinds::NCONF], all_removed[FAMKinds::NCONF];
  MPI_Allreduce(added, all_added, FAMKinds::NCONF, MPI_LMP_BIGINT, MPI_SUM, world);
  MPI_Allreduce(removed, all_removed, FAMKinds::NCONF, MPI_LMP_BIGINT, MPI_SUM, world);
  bigint nchange = 0;
  for (int k = 0; k < FAMKinds::NCONF; k++) nchange += all_added[k] + all_removed[k];
  if (me == 0 && (nchange || !setup_logged)) {
    bigint nb = atom->nbonds, na = atom->nangles, nd = atom->ndihedrals, ni = atom->nimpropers;
    utils::logmesg(lmp,
                   "fix fam/topology: {} bonds, {} angles, {} dihedrals, {} impropers; setup "
                   "normalisation added/removed slots: angles {}/{}, dihedrals {}/{}, "
                   "impropers {}/{}\n",
                   nb, na, nd, ni, all_added[0], all_removed[0], all_added[1], all_removed[1],
                   all_added[2], all_removed[2]);
  }
  setup_logged = 1;
}

/* ---------------------------------------------------------------------- */

void FixFAMTopology::pre_neighbor() {}

/* ----------------------------------------------------------------------
   after every neighbor build (positions = the build's reference positions):
   the contact candidates until the next build
------------------------------------------------------------------------- */

void FixFAMTopology::setup_post_neighbor()
{
  build_candidates(true);
  hold_positions();
  check_overlaps();
  check_step(true);
}

void FixFAMTopology::post_neighbor()
{
  build_candidates(false);
  hold_positions();
  // atoms may have changed rank or index: recount (collective) unless on every rank the same
  // atoms sit at the same local indices (contrib is kept per index; events update it in place)
  if (partners_valid) {
    int changed = !((int) counted.size() == atom->nlocal &&
                    std::equal(counted.begin(), counted.end(), atom->tag));
    int any = 0;
    MPI_Allreduce(&changed, &any, 1, MPI_INT, MPI_MAX, world);
    if (any) recount();
  }
  if (step_check_pending) {         // the same on every rank (events are global)
    step_check_pending = 0;
    check_step(false);
  }
}

/* ----------------------------------------------------------------------
   guards: a run that has lost its meaning stops with the cause
------------------------------------------------------------------------- */

// a NaN or inf in a position or velocity of a moving atom (distance tests with NaN are
// false: such an atom would form bonds with everything and break none). The finding goes
// into the gathered event list (post_integrate), so that every rank stops with error->all:
// error->one on the finding rank would MPI_Abort, and mpirun can lose the message then.
void FixFAMTopology::check_finite(std::vector<tagint> &mine)
{
  double **x = atom->x, **v = atom->v;
  const int *mask = atom->mask;
  const int bit = moving_bit();
  int nlast = atom->nlocal;
  if (checkgroup >= 0 && checkgroup == atom->firstgroup) nlast = atom->nfirst;
  for (int i = 0; i < nlast; i++) {
    if (!(mask[i] & bit)) continue;
    if (std::isfinite(x[i][0] + x[i][1] + x[i][2] + v[i][0] + v[i][1] + v[i][2])) continue;
    if (comm->me == 0)    // the values are known here only; the error follows on all ranks
      utils::logmesg(lmp, "fix fam/topology: atom {} on step {}: x = {} {} {}, v = {} {} {}\n",
                     atom->tag[i], update->ntimestep, x[i][0], x[i][1], x[i][2], v[i][0],
                     v[i][1], v[i][2]);
    mine.insert(mine.end(), {static_cast<tagint>(EV_NONFINITE), atom->tag[i], 0, 0});
    return;
  }
}

// set-up: an unbonded pair that may bond but is already closer than r0 (the fix would bond
// it at once, with a compressed spring that explodes)
void FixFAMTopology::check_overlaps()
{
  if (!createflag || !contactcheck) return;
  double **x = atom->x;
  const tagint *tag = atom->tag;
  for (const auto &c : candidates) {
    const int i = c[0], j = c[1], bt = c[2];
    const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
    const double r = sqrt(dx * dx + dy * dy + dz * dz);
    if (r >= r0[bt] * (1.0 - OVERLAP_MARGIN) || bonded_to(i, tag[j])) continue;
    error->one(FLERR,
               "Fix fam/topology: overlapping unbonded spheres: atoms {} and {} are {:.6g} apart, "
               "closer than the contact distance r0 = {:.6g} of bond type {}, and not bonded "
               "(the fix would bond them with a compressed spring); move them apart to at "
               "least r0 or list the bond in the data file",
               tag[i], tag[j], r, r0[bt], bt);
  }
}

// the step against the Gershgorin bound of the current bonds (fam_step_bound.h), at set-up
// and after bond events (only: the rows of these local atoms, the only ones an event changed);
// collective
void FixFAMTopology::check_step(bool setup, const std::vector<int> *only)
{
  if (step_set_by_bound) return;
  const double omega = stepbound->omega(moving_bit(), iswall, this, only, listcheck != 0);
  const double dt = update->dt;
  if (omega * dt <= FAMStepBound::VERLET_LIMIT) return;
  error->all(FLERR,
             "Fix fam/topology: unstable time step for the current bonds{}: omega_b dt = {:.4g} "
             "> {} (timestep {:.6g}, omega_b = {:.6g} the Gershgorin bound of the bond and "
             "Urey-Bradley springs of the moving atoms; velocity Verlet diverges above "
             "omega dt = 2); use timestep <= {:.6g} (SPEC: omega dt <= 0.2, i.e. {:.6g}) or fix "
             "fam/timestep",
             setup ? std::string(" at set-up")
                   : fmt::format(" after the bond events of step {}", update->ntimestep),
             omega * dt, FAMStepBound::VERLET_LIMIT, dt, omega,
             FAMStepBound::VERLET_LIMIT / omega, 0.2 / omega);
}

/* ----------------------------------------------------------------------
   fix_modify ID events FILE: start the event log (as the keyword events)
------------------------------------------------------------------------- */

int FixFAMTopology::modify_param(int narg, char **arg)
{
  if (strcmp(arg[0], "events") != 0) return 0;
  if (narg < 2) utils::missing_cmd_args(FLERR, "fix_modify fam/topology events", error);
  delete eventlog;
  eventlog = new FAMEventLog(lmp, arg[1], std::string("fix ") + id + " fam/topology");
  return 2;
}

/* ---------------------------------------------------------------------- */

void FixFAMTopology::post_integrate()
{
  if (checkgroup >= 0 && check_moved()) next_reneighbor = update->ntimestep;
  if (update->ntimestep % nevery) return;
  if (!breakflag && !createflag) return;
  if (!partners_valid)
    error->all(FLERR, "Fix fam/topology: bond graph not initialised (a run with 'pre no' after "
                      "a change of the special-list capacity is not supported)");

  // ghost positions are stale after the integrator's first half step

  comm->forward_comm();

  std::vector<tagint> mine;
  check_finite(mine);
  if (mine.empty()) {    // a non-finite atom makes the searches meaningless
    if (breakflag) find_breaks(mine);
    if (createflag) find_contacts(mine);
  }

  // gather all events on all ranks; sort and deduplicate

  std::vector<tagint> all;
  allgather_tags(mine, all);
  const int ntotal = static_cast<int>(all.size());
  if (ntotal == 0) return;
  std::vector<std::array<tagint, 4>> events;    // kind, tag1 < tag2, bond type
  for (int n = 0; n < ntotal; n += 4)
    events.push_back({all[n], all[n + 1], all[n + 2], all[n + 3]});
  std::sort(events.begin(), events.end());
  events.erase(std::unique(events.begin(), events.end()), events.end());
  for (auto &e : events)
    if (e[0] == EV_NONFINITE)
      error->all(FLERR,
                 "Fix fam/topology: atom {} has a non-finite position or velocity on step {}: "
                 "the run is meaningless from here on; causes: a time step too long for the "
                 "bonds, an impact too fast for the step, or a NaN/inf in the data file or a "
                 "velocity/set command",
                 e[1], update->ntimestep);
  if (eventlog) eventlog->write(events, EV_BREAK);

  // apply identically on every rank: breaks first, then creations

  bigint nb = 0, nf = 0;
  for (auto &e : events) {
    if (e[0] == EV_BREAK) {
      apply_break(e[1], e[2]);
      nb++;
    } else {
      apply_create(e[1], e[2], static_cast<int>(e[3]));
      nf++;
    }
  }
  nbroken += nb;
  nformed += nf;

  comm->forward_comm(this);

  // only atoms within 2 bonds of a changed bond's endpoints can change their
  // configurations or special lists (see affected_atoms)

  std::vector<int> touched;
  affected_atoms(events, touched);
  bigint added[FAMKinds::NCONF], removed[FAMKinds::NCONF];
  regenerate(added, removed, &touched);
  rebuild_special(&touched);
  recount(&touched);

  // topology neighbor lists must be rebuilt before the forces of this step: alone (the
  // pair lists then still hold newly bonded pairs, which the contact search skips, and
  // miss newly unbonded ones, which become candidates here) or with all other lists

  // the step check follows creations only: a break removes a bond and its tees, so it can
  // only lower every row of the bound; a creation changes the rows of the touched atoms only
  // (new bonds and the Urey-Bradley springs of new tees join atoms within 2 bonds of an
  // endpoint), so only theirs are summed (check_step; one filtered pass over the lists)
  if (topology_only) {
    if (!tlists) tlists = new FAMTopologyLists(lmp);
    tlists->after_events(touched, ref, listcheck);
    add_broken_candidates(events);
    if (nf) check_step(false, &touched);
  } else {
    next_reneighbor = update->ntimestep;
    step_check_pending = nf > 0;    // after this step's neighbor build (post_neighbor)
  }
}

/* ----------------------------------------------------------------------
   break events of this rank as (EV_BREAK, min tag, max tag, bond type):
   the bond list of the last neighbor build is current (every topology
   change rebuilds or patches it on the same step); its partners are the
   closest images
------------------------------------------------------------------------- */

void FixFAMTopology::find_breaks(std::vector<tagint> &ev)
{
  double **x = atom->x;
  int *mask = atom->mask;
  tagint *tag = atom->tag;
  int **bondlist = neighbor->bondlist;
  const int nbondlist = neighbor->nbondlist;
  for (int n = 0; n < nbondlist; n++) {
    const int i = bondlist[n][0], j = bondlist[n][1], bt = bondlist[n][2];
    if (bt <= 0) continue;
    if (!((mask[i] | mask[j]) & groupbit)) continue;
    const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
    if (dx * dx + dy * dy + dz * dz > ycr[bt] * ycr[bt]) {
      const tagint a = std::min(tag[i], tag[j]), b = std::max(tag[i], tag[j]);
      ev.insert(ev.end(), {EV_BREAK, a, b, bt});
    }
  }
}

/* ---------------------------------------------------------------------- */

void FixFAMTopology::apply_break(tagint u, tagint v)
{
  int *num_bond = atom->num_bond;
  int **bond_type = atom->bond_type;
  tagint **bond_atom = atom->bond_atom;
  const tagint ends[2][2] = {{u, v}, {v, u}};
  for (auto &e : ends) {
    int i = local_index(e[0]);
    if (i < 0) continue;
    int w = 0;
    for (int m = 0; m < num_bond[i]; m++) {
      if (bond_atom[i][m] == e[1]) continue;
      bond_atom[i][w] = bond_atom[i][m];
      bond_type[i][w] = bond_type[i][m];
      w++;
    }
    num_bond[i] = w;
    remove_partner(i, e[1]);
  }
}

/* ----------------------------------------------------------------------
   new bond u-v (u < v): with newton_bond on it is stored on u (the
   smaller tag), with newton_bond off on both atoms
------------------------------------------------------------------------- */

void FixFAMTopology::apply_create(tagint u, tagint v, int bt)
{
  int *num_bond = atom->num_bond;
  int **bond_type = atom->bond_type;
  tagint **bond_atom = atom->bond_atom;
  const tagint ends[2][2] = {{u, v}, {v, u}};
  for (int k = 0; k < 2; k++) {
    int i = local_index(ends[k][0]);
    if (i < 0) continue;
    if (k == 0 || !force->newton_bond) {
      if (num_bond[i] >= atom->bond_per_atom) {
        tagint t = ends[k][0];
        int cap = atom->bond_per_atom;
        error->one(FLERR,
                   "Fix fam/topology: atom {} would exceed {} bonds per atom; increase {} "
                   "(read_data or create_box keyword)",
                   t, cap, FAMKinds::EXTRA[FAMKinds::BOND]);
      }
      bond_type[i][num_bond[i]] = bt;
      bond_atom[i][num_bond[i]] = ends[k][1];
      num_bond[i]++;
    }
    add_partner(i, ends[k][1]);
  }
}

/* ----------------------------------------------------------------------
   every rank's tags concatenated in rank order into all, on every rank
   (collective; all is empty when no rank has any)
------------------------------------------------------------------------- */

void FixFAMTopology::allgather_tags(const std::vector<tagint> &mine, std::vector<tagint> &all)
{
  if (nprocs == 1) {    // every step calls this: no collective (and no allocation) on 1 rank
    all = mine;
    return;
  }
  int nmine = static_cast<int>(mine.size());
  std::vector<int> counts(nprocs), displs(nprocs);
  MPI_Allgather(&nmine, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
  int ntotal = 0;
  for (int p = 0; p < nprocs; p++) {
    displs[p] = ntotal;
    ntotal += counts[p];
  }
  all.assign(ntotal, 0);
  if (ntotal == 0) return;
  MPI_Allgatherv(mine.data(), nmine, MPI_LMP_TAGINT, all.data(), counts.data(), displs.data(),
                 MPI_LMP_TAGINT, world);
}

/* ---------------------------------------------------------------------- */

int FixFAMTopology::local_index(tagint t) const
{
  int j = atom->map(t);
  return (j >= 0 && j < atom->nlocal) ? j : -1;
}

int FixFAMTopology::atom_index(tagint t, const char *what) const
{
  int j = atom->map(t);
  if (j < 0)
    error->one(FLERR,
               "Fix fam/topology: atom {} ({}) is not known on this rank; ghost atoms must reach "
               "3 bonds (increase comm_modify cutoff)",
               t, what);
  return j;
}

bool FixFAMTopology::is_wall_tag(tagint t) const
{
  return iswall[atom->type[atom_index(t, "configuration atom")]] != 0;
}

/* ----------------------------------------------------------------------
   configurations local atom i must store, per kind, canonical, sorted
   (fam_configurations.h), typed: wall type if an atom is a wall atom
------------------------------------------------------------------------- */

void FixFAMTopology::desired_configurations(int i, std::vector<Conf> *out)
{
  auto partners = [&](tagint t) {
    int j = atom_index(t, "bond partner");
    std::vector<tagint> p(partner[j], partner[j] + npartner[j]);
    std::sort(p.begin(), p.end());
    return p;
  };
  struct Sink {
    FixFAMTopology *fix;
    std::vector<Conf> *out;
    void typed(int kind, tagint a, tagint b, tagint c, tagint d)
    {
      const bool wall = fix->is_wall_tag(a) || fix->is_wall_tag(b) || fix->is_wall_tag(c) ||
          (d && fix->is_wall_tag(d));
      if (wall && !fix->wallconfig) return;
      const int *types = kind == FAMKinds::ANGLE
          ? fix->angletype
          : (kind == FAMKinds::DIHEDRAL ? fix->dihedraltype : fix->impropertype);
      out[kind].push_back(make_conf(a, b, c, d, types[wall ? 1 : 0]));
    }
    void angle(tagint a, tagint c, tagint b) { typed(FAMKinds::ANGLE, a, c, b, 0); }
    void dihedral(tagint a, tagint b, tagint c, tagint d) { typed(FAMKinds::DIHEDRAL, a, b, c, d); }
    void improper(tagint c, tagint a, tagint b, tagint d) { typed(FAMKinds::IMPROPER, c, a, b, d); }
  } sink{this, out};

  for (int k = 0; k < FAMKinds::NCONF; k++) out[k].clear();
  FAMConfigurations::stored_by(atom->tag[i], force->newton_bond != 0, partners, sink);
  for (int k = 0; k < FAMKinds::NCONF; k++) sort_unique(out[k]);
}

/* ----------------------------------------------------------------------
   diff stored against implied configurations on every local atom
------------------------------------------------------------------------- */

void FixFAMTopology::regenerate(bigint *nadded, bigint *nremoved, const std::vector<int> *only)
{
  const int nlocal = atom->nlocal;
  const int nloop = only ? static_cast<int>(only->size()) : nlocal;
  using FAMKinds::NCONF;
  std::vector<Conf> want[NCONF];
  for (int k = 0; k < NCONF; k++) nadded[k] = nremoved[k] = 0;
  FAMKinds::Arrays arr[NCONF];
  for (int k = 0; k < NCONF; k++) arr[k] = FAMKinds::arrays(atom, k);

  for (int ii = 0; ii < nloop; ii++) {
    const int i = only ? (*only)[ii] : ii;
    desired_configurations(i, want);
    for (int k = 0; k < NCONF; k++) {
      int *num = arr[k].num, **typ = arr[k].type;
      tagint **const *at = arr[k].atom;
      const int natom = FAMKinds::NATOM[k];
      std::vector<Conf> &des = want[k];
      std::vector<char> matched(des.size(), 0);
      const int nold = num[i];
      int w = 0;
      for (int m = 0; m < nold; m++) {
        Conf c = make_conf(at[0][i][m], at[1][i][m], at[2][i][m], natom == 4 ? at[3][i][m] : 0,
                           typ[i][m]);
        auto it = std::lower_bound(des.begin(), des.end(), c);
        size_t pos = it - des.begin();
        if (it != des.end() && *it == c && !matched[pos]) {
          matched[pos] = 1;
          if (w != m) {
            for (int a = 0; a < natom; a++) at[a][i][w] = at[a][i][m];
            typ[i][w] = typ[i][m];
            if (ref) ref->copy_slot(k, i, m, w);
          }
          w++;
        } else {
          nremoved[k]++;
        }
      }
      for (size_t p = 0; p < des.size(); p++) {
        if (matched[p]) continue;
        if (w >= arr[k].per_atom) {
          tagint ti = atom->tag[i];
          int c = arr[k].per_atom;
          error->one(FLERR,
                     "Fix fam/topology: atom {} would exceed {} {}s per atom; increase {} "
                     "(read_data or create_box keyword)",
                     ti, c, FAMKinds::NAME[k], FAMKinds::EXTRA[k]);
        }
        if (des[p].type < 1 || des[p].type > arr[k].ntypes) {
          int t = des[p].type, nt = arr[k].ntypes;
          error->one(FLERR, "Fix fam/topology: {} type {} out of range 1-{}", FAMKinds::NAME[k],
                     t, nt);
        }
        for (int a = 0; a < natom; a++) at[a][i][w] = des[p].t[a];
        typ[i][w] = des[p].type;
        set_reference(k, i, w, des[p]);
        w++;
        nadded[k]++;
      }
      if (ref)
        for (int m = w; m < nold; m++) ref->clear_slot(k, i, m);
      num[i] = w;
    }
  }
}

/* ----------------------------------------------------------------------
   reference values of a new configuration from the current geometry
------------------------------------------------------------------------- */

void FixFAMTopology::set_reference(int kind, int i, int m, const Conf &c)
{
  if (!ref) return;
  double **x = atom->x;
  const int na = FAMKinds::NATOM[kind];
  const double *xp[4];
  for (int a = 0; a < na; a++)
    xp[a] = x[domain->closest_image(i, atom_index(c.t[a], "configuration atom"))];
  double vals[3] = {FAM_UNSET, FAM_UNSET, FAM_UNSET};
  if (kind == FAMKinds::ANGLE) {
    double cs, r13;
    if (FAMGeom::angle_reference(xp[0], xp[1], xp[2], cs, r13)) {
      vals[0] = cs;
      vals[1] = r13;
    }
  } else if (kind == FAMKinds::DIHEDRAL) {
    double cs, sw;
    if (FAMGeom::dihedral_reference(xp[0], xp[1], xp[2], xp[3], cs, sw)) vals[0] = cs;
  } else {
    double cs[3];
    bool def[3];
    FAMGeom::improper_reference(xp[0], xp[1], xp[2], xp[3], cs, def);
    for (int t = 0; t < 3; t++)
      if (def[t]) vals[t] = cs[t];
  }
  ref->set_slot(kind, i, m, vals);
}

/* ----------------------------------------------------------------------
   global counts (atom->nbonds etc.), output vector, coordination numbers
------------------------------------------------------------------------- */

void FixFAMTopology::recount(const std::vector<int> *only)
{
  const int nlocal = atom->nlocal;
  tagint *tag = atom->tag;
  int *type = atom->type;
  if (!only) {
    contrib.assign(nlocal, {0, 0, 0, 0, 0, 0});
    for (bigint &v : locsum) v = 0;
    counted.assign(tag, tag + nlocal);
  }
  const int nloop = only ? static_cast<int>(only->size()) : nlocal;
  for (int ii = 0; ii < nloop; ii++) {
    const int i = only ? (*only)[ii] : ii;
    std::array<bigint, 6> &c = contrib[i];
    for (int k = 0; k < 6; k++) locsum[k] -= c[k];
    c = {atom->num_bond[i], atom->num_angle[i], atom->num_dihedral[i], atom->num_improper[i],
         0, 0};
    int nagg = 0;
    const bool wi = iswall[type[i]];
    for (int k = 0; k < npartner[i]; k++) {
      const bool wj = is_wall_tag(partner[i][k]);
      if (!wi && !wj) nagg++;
      if (tag[i] < partner[i][k]) {
        if (!wi && !wj) c[4]++;
        else if (wi != wj) c[5]++;
      }
    }
    coord[i] = nagg;
    for (int k = 0; k < 6; k++) locsum[k] += c[k];
  }
  bigint tot[6];
  MPI_Allreduce(locsum, tot, 6, MPI_LMP_BIGINT, MPI_SUM, world);
  if (!force->newton_bond) {
    tot[0] /= 2;
    tot[1] /= 3;
    tot[2] /= 4;
    tot[3] /= 4;
  }
  atom->nbonds = tot[0];
  atom->nangles = tot[1];
  atom->ndihedrals = tot[2];
  atom->nimpropers = tot[3];
  outvec[0] = nbroken;
  outvec[1] = nformed;
  for (int k = 0; k < 6; k++) outvec[2 + k] = tot[k];
}

/* ---------------------------------------------------------------------- */

double FixFAMTopology::compute_vector(int n)
{
  return outvec[n];
}

/* ----------------------------------------------------------------------
   reverse communication: only the step bound's row sums (check_step)
------------------------------------------------------------------------- */

int FixFAMTopology::pack_reverse_comm(int n, int first, double *buf)
{
  return stepbound->pack_reverse(n, first, buf);
}

void FixFAMTopology::unpack_reverse_comm(int n, int *list, double *buf)
{
  stepbound->unpack_reverse(n, list, buf);
}

/* ----------------------------------------------------------------------
   restart: the cumulative counters (per-atom state is rebuilt from the
   bonds at every setup and needs no restart data)
------------------------------------------------------------------------- */

void FixFAMTopology::write_restart(FILE *fp)
{
  if (me == 0) {
    double list[3] = {2.0, static_cast<double>(nbroken), static_cast<double>(nformed)};
    int size = 3 * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 3, fp);
  }
}

void FixFAMTopology::restart(char *buf)
{
  auto list = reinterpret_cast<double *>(buf);
  if (static_cast<int>(list[0]) != 2)
    error->all(FLERR, "Fix fam/topology: incompatible restart data");
  nbroken = static_cast<bigint>(list[1]);
  nformed = static_cast<bigint>(list[2]);
  outvec[0] = nbroken;
  outvec[1] = nformed;
}
