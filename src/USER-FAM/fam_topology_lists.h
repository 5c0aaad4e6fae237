/* -*- c++ -*- ----------------------------------------------------------
   FAM for LAMMPS: the topology neighbor lists after bond events, patched
   instead of rebuilt (used by fix fam/topology with pair_style zero or
   none).

   Owns: its own list buffers (two per kind, used in turn), the patch of
   the bond/angle/dihedral/improper lists for the atoms an event touched,
   and the hand-over to FixFAMReference::patch_list() so the reference
   cache keeps the entries that were copied.

   Mirrors these LAMMPS internals (lammps wheel 2025.7.22 and LAMMPS
   4Feb2025; re-check them on an upgrade, keyword listcheck of fix
   fam/topology compares every patch with LAMMPS's own build):
   - NTopoBondAll/Partial, NTopoAngle*, NTopoDihedral*, NTopoImproper*
     ::build(): for every local atom i in order and every slot m of i, the
     row of the closest images of the mapped atoms (domain->closest_image),
     with newton_bond off only if i is the smallest index of the row; the
     rows of one storage atom form a block, blocks come in atom order;
   - Neighbor::build_topology() as the fallback (it also reports missing
     atoms as LAMMPS does), and the Neighbor::bondlist/nbondlist etc.
     members that LAMMPS's next neighbor build points back at its storage.
------------------------------------------------------------------------- */

#ifndef LMP_FAM_TOPOLOGY_LISTS_H
#define LMP_FAM_TOPOLOGY_LISTS_H

#include "fam_kinds.h"
#include "pointers.h"

#include <vector>

namespace LAMMPS_NS {

class FAMTopologyLists : protected Pointers {
 public:
  FAMTopologyLists(class LAMMPS *);
  ~FAMTopologyLists() override;
  // the topology lists after the events of this step: touched = the sorted local atoms
  // whose bonds or configurations may have changed (no atom changed its index since the
  // last neighbor build).  listcheck: compare with build_topology() (error if different)
  void after_events(const std::vector<int> &touched, class FixFAMReference *ref, bool listcheck);

 private:
  int **tlist[FAMKinds::NKIND][2];    // own list storage per kind, two buffers (ping-pong)
  int tcap[FAMKinds::NKIND][2];
  // the last patch per kind: runs copied from the old list, new entries with their slots
  std::vector<FAMKinds::PatchRun> truns[FAMKinds::NKIND];
  std::vector<FAMKinds::PatchNew> tnews[FAMKinds::NKIND];
  std::vector<int> terows;    // work space: the new rows of the touched atoms
  struct Block {    // a touched atom's entries [lo, hi) in the old list, its new ones
    int lo, hi, first, count;
  };
  std::vector<Block> tblocks;
  bool patch_kind(int kind, const std::vector<int> &touched, int **src, int nsrc, int &nout);
};

}    // namespace LAMMPS_NS

#endif
