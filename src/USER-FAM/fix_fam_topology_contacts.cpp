/* ----------------------------------------------------------------------
   FAM for LAMMPS: fix fam/topology, the contact search and the skin check.

   Owns: the contact candidates (unbonded pairs within r0 + skin of a bond
   type they may form, refreshed after every neighbor build and tested by
   find_contacts() on event steps), the set-up checks the search needs, and
   with keyword neighcheck the fix's own skin check (hold_positions,
   check_moved) and hashed-cell search (search_cells) that replace LAMMPS's
   check and pair list for the moving atoms (the deck runs with pair_style
   none).

   Mirrors these LAMMPS internals (lammps wheel 2025.7.22 and LAMMPS
   4Feb2025; re-check them on an upgrade):
   - Neighbor::decide()/check_distance(): a rebuild is due when an atom
     moved more than skin/2 since the last build (the criterion of a box
     that is not periodic or does not change; neighcheck refuses a
     changing periodic box, where LAMMPS shrinks the trigger);
   - the completeness of the pair lists that follows from it (a pair
     farther than cutoff + skin at the build cannot come within the cutoff
     before the next one), used for the candidates of both searches;
   - NeighRequest REQ_OCCASIONAL and Neighbor::build_one() (pair-list
     search), Neighbor::nex_type/ex1_type/ex2_type/nex_group/nex_mol
     (exclusions), Atom::firstgroup/nfirst (atom_modify first);
   - the 1-2 special weight 0 of bonded pairs, which keeps them out of the
     pair lists (the cell search skips bonded pairs the same way).
------------------------------------------------------------------------- */

#include "fix_fam_topology.h"

#include "atom.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "memory.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

/* ----------------------------------------------------------------------
   set-up (from init()): the search that bond creation needs, and its
   requirements
------------------------------------------------------------------------- */

void FixFAMTopology::init_contacts()
{
  // creation needs the contact search: the fix's own cells with neighcheck (the atoms
  // outside the group never move), else an occasional pair list reaching r0 of every
  // created bond type

  // (list is not reset here: LAMMPS calls init_list() only when the requests change)
  ownsearch = createflag && checkgroup >= 0;
  if (ownsearch) {
    cellsize = 0.0;
    for (auto &b : bondtype_args) cellsize = MAX(cellsize, r0[b[2]] + neighbor->skin);
  } else if (createflag) {
    if (!force->pair)
      error->all(FLERR,
                 "Fix fam/topology bond creation requires the neighcheck keyword or a pair "
                 "style whose cutoff reaches r0 of the created bonds, e.g. pair_style zero {:.8g}",
                 ycr_max);
    for (auto &b : bondtype_args) {
      double cutsq = force->pair->cutsq[b[0]][b[1]];
      double r0b = r0[b[2]];
      if (cutsq < r0b * r0b) {
        double cut = std::sqrt(cutsq);
        error->all(FLERR,
                   "Fix fam/topology: pair cutoff {:.8g} for atom types {} {} is below r0 = {:.8g} "
                   "of bond type {}; use e.g. pair_style zero {:.8g}",
                   cut, b[0], b[1], r0b, b[2], ycr_max);
      }
    }
    // neighbor exclusions also apply to the occasional list: they would hide contacts
    for (auto &b : bondtype_args)
      for (int m = 0; m < neighbor->nex_type; m++) {
        const int e1 = neighbor->ex1_type[m], e2 = neighbor->ex2_type[m];
        if ((e1 == b[0] && e2 == b[1]) || (e1 == b[1] && e2 == b[0]))
          error->all(FLERR,
                     "Fix fam/topology: neigh_modify exclude type {} {} hides the contacts that "
                     "form bonds of type {}",
                     e1, e2, b[2]);
      }
    if ((neighbor->nex_group || neighbor->nex_mol) && me == 0)
      error->warning(FLERR, "Fix fam/topology: neigh_modify group/molecule exclusions also "
                            "hide contacts from bond creation");
    neighbor->add_request(this, NeighConst::REQ_OCCASIONAL);
  }

  if (checkgroup >= 0 && domain->box_change &&
      (domain->xperiodic || domain->yperiodic || domain->zperiodic))
    error->all(FLERR, "Fix fam/topology neighcheck does not support a periodic box that changes "
                      "size or shape (LAMMPS then shrinks the skin trigger); remove neighcheck");
  for (int i = 0; i <= atom->ntypes; i++)
    for (int j = 0; j <= atom->ntypes; j++) {
      const int bt = bondtype_of[i][j];
      candcutsq[i][j] = bt ? (r0[bt] + neighbor->skin) * (r0[bt] + neighbor->skin) : 0.0;
    }
  candidates.clear();
  nsorted = 0;
}

/* ----------------------------------------------------------------------
   neighcheck: remember where the moving atoms are; atoms outside the
   group must not move
------------------------------------------------------------------------- */

void FixFAMTopology::hold_positions()
{
  if (checkgroup < 0) return;
  if (atom->nmax > maxhold) {
    maxhold = atom->nmax;
    memory->destroy(xhold);
    memory->create(xhold, maxhold, 3, "fam/topology:xhold");
  }
  double **x = atom->x, **v = atom->v;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  int moving = 0;
  for (int i = 0; i < nlocal; i++) {
    if (mask[i] & checkbit) {
      xhold[i][0] = x[i][0];
      xhold[i][1] = x[i][1];
      xhold[i][2] = x[i][2];
    } else if (v[i][0] != 0.0 || v[i][1] != 0.0 || v[i][2] != 0.0)
      moving = 1;
  }
  int anymoving;
  MPI_Allreduce(&moving, &anymoving, 1, MPI_INT, MPI_MAX, world);
  if (anymoving)
    error->all(FLERR, "Fix fam/topology neighcheck {}: an atom outside the group has a nonzero "
                      "velocity (only atoms that never move may be left out of the skin check)",
               group->names[checkgroup]);
}

/* ----------------------------------------------------------------------
   neighcheck: 1 if an atom of the group moved more than half the skin
   since the last build (LAMMPS's own criterion for a box that is not
   periodic or does not change), on every rank
------------------------------------------------------------------------- */

int FixFAMTopology::check_moved()
{
  double **x = atom->x;
  int *mask = atom->mask;
  int nlocal = atom->nlocal;
  if (checkgroup == atom->firstgroup) nlocal = atom->nfirst;
  const double trigger = 0.25 * neighbor->skin * neighbor->skin;
  double d2max = 0.0;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & checkbit)) continue;
    const double dx = x[i][0] - xhold[i][0], dy = x[i][1] - xhold[i][1],
                 dz = x[i][2] - xhold[i][2];
    const double d2 = dx * dx + dy * dy + dz * dz;
    if (d2 > d2max) d2max = d2;
  }
  double all = d2max;    // (every step: no collective on 1 rank)
  if (nprocs > 1) MPI_Allreduce(&d2max, &all, 1, MPI_DOUBLE, MPI_MAX, world);
  maxdisp = sqrt(all);    // no atom moved farther since the last build (find_events)
  return all > trigger;
}

/* ----------------------------------------------------------------------
   LAMMPS rebuilds the lists before any atom has moved more than skin/2
   from its position at the last build, so a pair farther apart than
   r0 + skin now cannot come within r0 before the next build: only the
   pairs within r0 + skin of a created bond type are kept.  The same
   assumption makes the pair lists themselves complete.
------------------------------------------------------------------------- */

void FixFAMTopology::build_candidates(bool setup)
{
  candidates.clear();
  nsorted = 0;
  if (!createflag) return;
  if (ownsearch) {
    search_cells(setup && static_bondable());
    sort_candidates();
    return;
  }
  if (!list) return;
  neighbor->build_one(list);
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  const int inum = list->inum;
  int *ilist = list->ilist;
  int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    if (i >= nlocal) continue;
    const int *jlist = firstneigh[i];
    for (int jj = 0; jj < numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      if (!candidate_pair(i, j)) continue;
      candidates.push_back({i, j, bondtype_of[type[i]][type[j]]});
    }
  }
  sort_candidates();
}

/* ----------------------------------------------------------------------
   neighcheck: the candidates in order of their gap |x_i - x_j| - r0 at the
   build.  With every atom within maxdisp of its build position (check_moved),
   a pair is now at least gap - 2 maxdisp beyond r0, so find_events stops at
   the first candidate with gap > 2 maxdisp (the same events: exact).  Pairs
   added later (add_broken_candidates) follow the sorted part and are always
   tested.
------------------------------------------------------------------------- */

void FixFAMTopology::sort_candidates()
{
  nsorted = 0;
  if (checkgroup < 0) return;    // no displacement bound: every candidate is tested
  double **x = atom->x;
  const size_t n = candidates.size();
  std::vector<std::pair<double, size_t>> order(n);
  for (size_t k = 0; k < n; k++) {
    const auto &c = candidates[k];
    const double dx = x[c[0]][0] - x[c[1]][0], dy = x[c[0]][1] - x[c[1]][1],
                 dz = x[c[0]][2] - x[c[1]][2];
    order[k] = {sqrt(dx * dx + dy * dy + dz * dz) - r0[c[2]], k};
  }
  std::sort(order.begin(), order.end());
  std::vector<std::array<int, 3>> sorted(n);
  candgap.resize(n);
  for (size_t k = 0; k < n; k++) {
    sorted[k] = candidates[order[k].second];
    candgap[k] = order[k].first;
  }
  candidates.swap(sorted);
  nsorted = n;
}

bool FixFAMTopology::candidate_pair(int i, int j) const
{
  double **x = atom->x;
  const int *type = atom->type, *mask = atom->mask;
  const tagint *tag = atom->tag;
  const int itype = type[i], jtype = type[j];
  const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
  if (dx * dx + dy * dy + dz * dz > candcutsq[itype][jtype]) return false;    // also: no type
  if (!contact_allowed(itype, jtype, mask[i] & groupbit, mask[j] & groupbit)) return false;
  return tag[i] != tag[j];
}

/* ----------------------------------------------------------------------
   1 if two atoms outside the neighcheck group (they never move) could
   form a bond: a bond type joins two of their atom types.  Such pairs
   are searched only at set-up: their distance never changes, so they
   bond on the first step or never.
------------------------------------------------------------------------- */

int FixFAMTopology::static_bondable()
{
  const int ntypes = atom->ntypes;
  std::vector<int> mine(ntypes + 1, 0), all(ntypes + 1, 0);
  const int *mask = atom->mask, *type = atom->type;
  for (int i = 0; i < atom->nlocal; i++)
    if (!(mask[i] & checkbit)) mine[type[i]] = 1;
  MPI_Allreduce(mine.data(), all.data(), ntypes + 1, MPI_INT, MPI_MAX, world);
  for (int a = 1; a <= ntypes; a++)
    for (int b = a; b <= ntypes; b++)
      if (all[a] && all[b] && bondtype_of[a][b]) return 1;
  return 0;
}

/* ----------------------------------------------------------------------
   own contact search (neighcheck): every owned and ghost atom goes into
   a cubic cell of size max(r0) + skin, keyed by a hash of its integer
   cell coordinates (no grid over the box, which grows without bound when
   fragments fly off; two cells with the same key merge, which only adds
   pairs to test).  Each owned atom of the group (all owned atoms if
   all_local) tests the atoms of its 27 neighbouring cells.  A pair of two
   searched owned atoms is kept once (smaller tag first); the others as
   found (events are deduplicated across ranks anyway).  Same pairs as the
   pair-list search: all unbonded pairs within r0 + skin that can bond.
   Two cell indices: the group's atoms, made at every build, and the
   atoms outside the group (they never move: a wall), kept while the same
   atoms sit at the same indices and positions (compared exactly) and the
   skin is the same.  The static cells are as large as the longest
   candidate cutoff of a pair with a static atom (the wall's r0 is shorter
   than the aggregate's), and an atom farther than that from the static
   atoms' bounding box does not search them.
------------------------------------------------------------------------- */

void FixFAMTopology::CellIndex::index()
{
  std::sort(atoms.begin(), atoms.end());
  range.clear();
  const int n = static_cast<int>(atoms.size());
  for (int b = 0; b < n;) {
    int e = b + 1;
    while (e < n && atoms[e].first == atoms[b].first) e++;
    range[atoms[b].first] = {b, e};
    b = e;
  }
}

void FixFAMTopology::search_cells(bool all_local)
{
  double **x = atom->x;
  int *mask = atom->mask;
  int *type = atom->type;
  tagint *tag = atom->tag;
  const int nlocal = atom->nlocal;
  const int nall = nlocal + atom->nghost;
  auto cell = [](double c, double inv) { return static_cast<long long>(std::floor(c * inv)); };
  auto key = [](long long ix, long long iy, long long iz) {
    return static_cast<unsigned long long>(ix) * 73856093ULL ^
        static_cast<unsigned long long>(iy) * 19349663ULL ^
        static_cast<unsigned long long>(iz) * 83492791ULL;
  };
  const double inv = 1.0 / cellsize;
  auto cellkey = [&](int i, double cinv) {
    return key(cell(x[i][0], cinv), cell(x[i][1], cinv), cell(x[i][2], cinv));
  };

  // the static atoms (outside the group) as (index, tag, position): their cell index is
  // rebuilt only when these change (new ghosts, an exchange, a new run, another skin)
  bool same = staticvalid && staticskin == neighbor->skin;
  size_t ns = 0;
  movingcells.atoms.clear();
  for (int i = 0; i < nall; i++) {
    if (mask[i] & checkbit) {
      movingcells.atoms.push_back({cellkey(i, inv), i});
      continue;
    }
    if (same) {
      same = ns < staticatoms.size() && staticatoms[ns].first == i &&
          staticatoms[ns].second == tag[i] && staticx[3 * ns] == x[i][0] &&
          staticx[3 * ns + 1] == x[i][1] && staticx[3 * ns + 2] == x[i][2];
    }
    ns++;
  }
  if (!same || ns != staticatoms.size()) {
    staticatoms.clear();
    staticx.clear();
    staticcells.atoms.clear();
    // their cells are as large as the longest cutoff of a pair with one of them (a wall
    // sphere bonds at a shorter r0 than two aggregate spheres), at most cellsize
    std::vector<char> present(atom->ntypes + 1, 0);
    for (int d = 0; d < 3; d++) {
      staticlo[d] = INFINITY;
      statichi[d] = -INFINITY;
    }
    for (int i = 0; i < nall; i++) {
      if (mask[i] & checkbit) continue;
      staticatoms.push_back({i, tag[i]});
      staticx.insert(staticx.end(), {x[i][0], x[i][1], x[i][2]});
      present[type[i]] = 1;
      for (int d = 0; d < 3; d++) {
        staticlo[d] = std::min(staticlo[d], x[i][d]);
        statichi[d] = std::max(statichi[d], x[i][d]);
      }
    }
    double cutsq = 0.0;
    for (int b = 1; b <= atom->ntypes; b++)
      if (present[b])
        for (int a = 1; a <= atom->ntypes; a++) cutsq = std::max(cutsq, candcutsq[a][b]);
    staticcell = cutsq > 0.0 ? std::min(std::sqrt(cutsq), cellsize) : cellsize;
    const double sinv = 1.0 / staticcell;
    for (const auto &sa : staticatoms)
      staticcells.atoms.push_back({cellkey(sa.first, sinv), sa.first});
    staticcells.index();
    staticskin = neighbor->skin;
    staticvalid = true;
  }
  movingcells.index();
  const double sinv = 1.0 / staticcell;

  int nlast = nlocal;
  if (!all_local && checkgroup == atom->firstgroup) nlast = atom->nfirst;
  for (int i = 0; i < nlast; i++) {
    if (!all_local && !(mask[i] & checkbit)) continue;
    // the static atoms within reach lie in the box around them grown by staticcell
    bool nearstatic = !staticatoms.empty();
    for (int d = 0; d < 3 && nearstatic; d++)
      nearstatic = x[i][d] >= staticlo[d] - staticcell && x[i][d] <= statichi[d] + staticcell;
    for (const CellIndex *ci : {&movingcells, &staticcells}) {
      const bool isstatic = ci == &staticcells;
      if (isstatic && !nearstatic) continue;
      const double cinv = isstatic ? sinv : inv;
      const long long cx = cell(x[i][0], cinv), cy = cell(x[i][1], cinv),
                      cz = cell(x[i][2], cinv);
      int seen[27], nseen = 0;
      for (int dx = -1; dx <= 1; dx++)
        for (int dy = -1; dy <= 1; dy++)
          for (int dz = -1; dz <= 1; dz++) {
            auto it = ci->range.find(key(cx + dx, cy + dy, cz + dz));
            if (it == ci->range.end()) continue;
            const int b = it->second.first, e = it->second.second;
            if (std::find(seen, seen + nseen, b) != seen + nseen) continue;    // merged key
            seen[nseen++] = b;
            for (int p = b; p < e; p++) {
              const int j = ci->atoms[p].second;
              if (j == i) continue;
              if (j < nlocal && (all_local || (mask[j] & checkbit)) && tag[j] < tag[i]) continue;
              if (!candidate_pair(i, j)) continue;
              // bonded pairs are no candidates (as in the pair lists, where 1-2 pairs have
              // weight 0); a pair whose bond breaks is added by add_broken_candidates()
              if (bonded_to(i, tag[j])) continue;
              candidates.push_back({i, j, bondtype_of[type[i]][type[j]]});
            }
          }
    }
  }
}

/* ----------------------------------------------------------------------
   a pair whose bond just broke was no pair-list entry (1-2 weight 0) but
   can touch again: a contact candidate until the next neighbor build
------------------------------------------------------------------------- */

void FixFAMTopology::add_broken_candidates(const std::vector<std::array<tagint, 4>> &events)
{
  if (!createflag) return;
  int *mask = atom->mask;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  for (const auto &e : events) {
    if (e[0] != EV_BREAK) continue;
    int i = atom->map(e[1]);
    tagint other = e[2];
    if (i < 0 || i >= nlocal) {
      i = atom->map(e[2]);
      other = e[1];
    }
    if (i < 0 || i >= nlocal) continue;
    int j = atom->map(other);
    if (j < 0) continue;
    j = domain->closest_image(i, j);
    const int bt = bondtype_of[type[i]][type[j]];
    if (!bt) continue;
    if (!contact_allowed(type[i], type[j], mask[i] & groupbit, mask[j] & groupbit)) continue;
    candidates.push_back({i, j, bt});
  }
}

/* ----------------------------------------------------------------------
   creation events of this rank as (EV_CREATE, min tag, max tag, bond
   type): only the candidates of the last neighbor build can touch
------------------------------------------------------------------------- */

void FixFAMTopology::find_contacts(std::vector<tagint> &ev)
{
  double **x = atom->x;
  tagint *tag = atom->tag;
  // sorted part (neighcheck): nothing beyond gap 2 maxdisp can touch (sort_candidates);
  // the 1e-9 y_cr margin keeps rounding-level contacts in the full test
  const double reach = 2.0 * maxdisp + 1.0e-9 * ycr_max;
  const size_t n = candidates.size();
  for (size_t k = 0; k < n; k++) {
    if (k < nsorted && candgap[k] > reach) {
      k = nsorted - 1;    // skip the rest of the sorted part; test the appended ones
      continue;
    }
    const auto &c = candidates[k];
    const int i = c[0], j = c[1], bt = c[2];
    const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
    const double rsq = dx * dx + dy * dy + dz * dz;
    if (rsq > r0[bt] * r0[bt]) continue;
    if (bonded_to(i, tag[j])) continue;
    // guard: within one step the pair came from beyond r0 to deep inside it
    const double rdeep = r0[bt] * (1.0 - CREATE_DEPTH);
    if (contactcheck && rsq < rdeep * rdeep)
      error->one(FLERR,
                 "Fix fam/topology: atoms {} and {} meet at r = {:.6g}, more than {:g} % inside "
                 "the contact distance r0 = {:.6g}, on step {}: they moved through each other "
                 "within one step (the time step is too long for the bonds or the impact too "
                 "fast for the step); reduce the time step",
                 tag[i], tag[j], sqrt(rsq), 100.0 * CREATE_DEPTH, r0[bt], update->ntimestep);
    const tagint a = std::min(tag[i], tag[j]), b = std::max(tag[i], tag[j]);
    ev.insert(ev.end(), {EV_CREATE, a, b, bt});
  }
}
