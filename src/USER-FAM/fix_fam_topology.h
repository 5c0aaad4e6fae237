/* -*- c++ -*- ----------------------------------------------------------
   FAM for LAMMPS: fix fam/topology.

   Bonds break when stretched past y_cr of their type and form when two
   unbonded particles come within r0 of the bond type declared for their
   atom-type pair.  After every step with events, the tees (angles),
   torsions (dihedrals) and inversions (impropers) implied by the bond
   graph are regenerated: configurations no longer implied are removed,
   new ones are added in canonical orientation (docs/architecture.md) with
   reference values from the current geometry (FixFAMReference), survivors
   are left untouched.  atom->special is kept consistent with the bonds.

   Events are found on every rank, gathered on all ranks, sorted and
   deduplicated and then applied identically everywhere, so the event
   sequence does not depend on the number of ranks or on newton_bond.

   The fix owns a per-atom list of bond partners (tags), migrated with the
   atoms and forward-communicated to ghosts; it is rebuilt from the bonds
   at every setup (the bonds are the truth).  It also owns the wall atom
   types (keyword walltypes), which fix fam/damping reads from it
   (wall_types()).  See docs/styles/fix_fam_topology.md.

   Files (each says which LAMMPS internals it mirrors):
     fix_fam_topology.cpp           set-up, event application, bond edits,
                                    configuration diff, counts, restart
     fix_fam_topology_contacts.cpp  contact candidates and the neighcheck skin
                                    check (own hashed-cell search)
     fix_fam_topology_graph.cpp     partner lists (per-atom state, comm),
                                    affected atoms, special lists
     fam_topology_lists.*           the topology neighbor lists patched after
                                    events (NTopo builders)
     fam_configurations.h           the configurations a bond graph implies
                                    (pure function)
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(fam/topology,FixFAMTopology);
// clang-format on
#else

#ifndef LMP_FIX_FAM_TOPOLOGY_H
#define LMP_FIX_FAM_TOPOLOGY_H

#include "fix.h"

#include <array>
#include <unordered_map>
#include <vector>

namespace LAMMPS_NS {

class FixFAMTopology : public Fix {
 public:
  FixFAMTopology(class LAMMPS *, int, char **);
  ~FixFAMTopology() override;
  int setmask() override;
  void post_constructor() override;
  void init() override;
  void init_list(int, class NeighList *) override;
  void setup_pre_neighbor() override;
  void pre_neighbor() override;
  void setup_post_neighbor() override;
  void post_neighbor() override;
  void post_integrate() override;
  double compute_vector(int) override;
  int modify_param(int, char **) override;    // fix_modify ID events FILE
  // bonds broken + formed so far (global: the same on every rank); fix fam/timestep
  // re-evaluates its bound when this changes
  bigint event_count() const { return nbroken + nformed; }
  // [itype] 1 if atom type itype is a wall type (keyword walltypes; 0..ntypes); fix
  // fam/damping reads its wall types from here
  const int *wall_types() const { return iswall; }
  // the wall types as given (or defaulted), ascending
  const std::vector<int> &wall_type_list() const { return walltype_args; }
  // the one fix fam/topology of the run (error naming who needs it otherwise)
  static FixFAMTopology *find(class LAMMPS *, const char *who);
  // the atom types following keyword walltypes at arg[iarg]; iarg moves past them
  static std::vector<int> parse_walltypes(class LAMMPS *, const char *style, int narg,
                                          char **arg, int &iarg);

  int pack_forward_comm(int, int *, double *, int, int *) override;
  void unpack_forward_comm(int, int, double *) override;
  int pack_reverse_comm(int, int, double *) override;       // for the step bound
  void unpack_reverse_comm(int, int *, double *) override;

  double memory_usage() override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  void write_restart(FILE *) override;
  void restart(char *) override;

  // one configuration: up to 4 tags (unused = 0) and its type
  struct Conf {
    std::array<tagint, 4> t;
    int type;
    bool operator<(const Conf &o) const { return t < o.t || (t == o.t && type < o.type); }
    bool operator==(const Conf &o) const { return t == o.t && type == o.type; }
  };

 private:
  // event kinds: (kind, tag1 < tag2, bond type); EV_NONFINITE (kind, atom tag, 0, 0) is no
  // event but the guard's finding, gathered with the events so that every rank stops
  enum { EV_BREAK = 0, EV_CREATE = 1, EV_NONFINITE = 2 };
  int me, nprocs;
  int breakflag, createflag, wallconfig;
  int **bondtype_of;     // [itype][jtype] -> bond type created on contact (0: none)
  int *iswall;           // [itype] 1 if wall type
  int angletype[2], dihedraltype[2], impropertype[2];    // [0] aggregate, [1] with wall
  std::vector<std::array<int, 3>> bondtype_args;        // user bondtypes triples
  std::vector<int> walltype_args;

  double *ycr, *r0;      // per bond type, from bond_style fam
  double ycr_max;
  int build13, build14;  // which special sections LAMMPS builds for this special_bonds

  class NeighList *list;
  class FixFAMReference *ref;
  class FAMEventLog *eventlog;    // keyword events FILE (fam_event_log.h), nullptr: none

  // ---- contact search and skin check (fix_fam_topology_contacts.cpp) ----------------
  // contact candidates: pairs (local i, j, bond type) within r0 + skin at the last neighbor
  // build (no other pair can reach r0 before the next one)
  std::vector<std::array<int, 3>> candidates;
  std::vector<double> candgap;    // neighcheck: gap |x_i - x_j| - r0 at the build, ascending
  size_t nsorted = 0;              // candidates[0, nsorted) are sorted by candgap
  double maxdisp = 0.0;            // neighcheck: largest displacement since the last build
  double **candcutsq;    // [itype][jtype] (r0 + skin)^2 of the created bond type, 0: none
  // neighcheck GROUP: the skin check of the neighbor lists over the atoms of GROUP only
  int checkgroup, checkbit;    // group index (-1: off) and bitmask
  int maxhold;
  double **xhold;              // positions of the GROUP atoms at the last neighbor build
  // own search (neighcheck): cells of size max(r0) + skin over all owned and ghost atoms
  int ownsearch;                // 1: own cell search (neighcheck and bond creation)
  double cellsize;
  struct CellIndex {
    std::vector<std::pair<unsigned long long, int>> atoms;    // (cell key, atom), sorted
    std::unordered_map<unsigned long long, std::pair<int, int>> range;    // key -> [begin, end)
    void index();                                             // sort atoms, fill range
  };
  // the atoms outside the neighcheck group never move: their cells are kept while the same
  // atoms sit at the same indices and positions (staticatoms, staticx: compared exactly at
  // every build), the group's are made per build
  CellIndex movingcells, staticcells;
  std::vector<std::pair<int, tagint>> staticatoms;    // (index, tag) of the static atoms
  std::vector<double> staticx;                        // their positions
  double staticcell = 0.0;     // the cell size of staticcells: the longest candidate cutoff
                               // of a pair with a static atom (cellsize if there is none)
  double staticskin = 0.0;     // the skin staticcell was made for
  double staticlo[3] = {0.0, 0.0, 0.0}, statichi[3] = {0.0, 0.0, 0.0};    // their bounding box
  bool staticvalid = false;

  void init_contacts();
  void build_candidates(bool setup);
  void sort_candidates();
  int static_bondable();
  void search_cells(bool all_local);
  int check_moved();
  void hold_positions();
  void add_broken_candidates(const std::vector<std::array<tagint, 4>> &events);
  void find_contacts(std::vector<tagint> &ev);
  // i and j (local i) are within r0 + skin of a bond type they may form by contact, and
  // not two images of one atom (the test of both contact searches)
  bool candidate_pair(int i, int j) const;
  // a contact of these atom types may form a bond: both atoms in the fix group, or one in it
  // and the other a wall atom (the bond type itself is bondtype_of)
  bool contact_allowed(int itype, int jtype, bool gi, bool gj) const
  {
    return (gi && gj) || (gi && iswall[jtype]) || (gj && iswall[itype]);
  }

  // ---- topology lists after events (fam_topology_lists.*) ---------------------------
  int fullrebuild;         // -1: automatic, 0: topology lists only, 1: full reneighbor
  int topology_only;       // what init() decided
  int listcheck;           // keyword: compare every patch with build_topology()
  class FAMTopologyLists *tlists;

  // ---- guards against meaningless runs (fix_fam_topology.cpp) ----------------------
  // an unbonded pair closer than r0 (1 - OVERLAP_MARGIN) at set-up overlaps
  static constexpr double OVERLAP_MARGIN = 1.0e-6;
  // a bond created at r < r0 (1 - CREATE_DEPTH): the atoms moved through each other
  static constexpr double CREATE_DEPTH = 0.05;
  class FAMStepBound *stepbound;    // Gershgorin bound of the bonds (fam_step_bound.h)
  int step_check_pending;           // events applied, lists rebuilt later: check the step then
  int step_set_by_bound;            // a fix fam/timestep sets the step from the same bound
  int contactcheck;                 // keyword: refuse contacts deep inside r0 (both checks)
  void check_finite(std::vector<tagint> &mine);
  void check_overlaps();
  void check_step(bool setup, const std::vector<int> *only = nullptr);
  int moving_bit() const { return checkgroup >= 0 ? checkbit : groupbit; }

  // ---- the fix itself (fix_fam_topology.cpp) ----------------------------------------
  // per-atom state
  int maxpartner;        // capacity of partner lists (atom->maxspecial)
  int *npartner;         // # of bond partners
  tagint **partner;      // tags of bond partners
  double *coord;         // # of aggregate-aggregate bonds (per-atom output)
  int partners_valid;

  // counters and cached output
  bigint nbroken, nformed;
  double outvec[8];
  int setup_logged;    // the setup summary was printed once

  void build_partners();
  void allgather_tags(const std::vector<tagint> &, std::vector<tagint> &);
  int local_index(tagint) const;
  int atom_index(tagint, const char *) const;
  bool is_wall_tag(tagint) const;
  // tag t is a bond partner of local atom i
  bool bonded_to(int i, tagint t) const
  {
    for (int k = 0; k < npartner[i]; k++)
      if (partner[i][k] == t) return true;
    return false;
  }
  void find_breaks(std::vector<tagint> &);
  void apply_break(tagint, tagint);
  void apply_create(tagint, tagint, int);
  void add_partner(int, tagint);
  void remove_partner(int, tagint);
  void desired_configurations(int, std::vector<Conf> *);
  // only: local indices to process (nullptr: all local atoms)
  void regenerate(bigint *nadded, bigint *nremoved, const std::vector<int> *only = nullptr);
  void rebuild_special(const std::vector<int> *only = nullptr);
  void affected_atoms(const std::vector<std::array<tagint, 4>> &events, std::vector<int> &out);
  // counts of bonds, configurations and aggregate/wall bonds (output 3-8) and coord[]:
  // all local atoms (setup, every neighbor build: atoms may have moved between ranks or
  // indices) or only the given ones (after events: the others did not change)
  void recount(const std::vector<int> *only = nullptr);
  std::vector<std::array<bigint, 6>> contrib;    // per local atom, valid until the next build
  std::vector<tagint> counted;    // the local atoms (tags by index) contrib was made for
  bigint locsum[6];                               // this rank's sum of contrib
  void set_reference(int kind, int i, int m, const Conf &);
};

}    // namespace LAMMPS_NS

#endif
#endif
