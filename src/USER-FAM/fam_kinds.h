/* -*- c++ -*- ----------------------------------------------------------
   FAM for LAMMPS: the interaction kinds (bond, angle, dihedral, improper),
   defined once for every file of the plugin.

   Owns: the kind numbering, atoms per entry, names, the per-atom topology
   arrays and neighbor topology lists of each kind, and the rule for which
   atom stores an entry.

   Mirrors these LAMMPS internals (checked against the lammps wheel
   2025.7.22 and LAMMPS 4Feb2025; a LAMMPS upgrade that changes them breaks
   here):
   - Atom: num_bond/bond_type/bond_atom, num_angle/angle_type/angle_atom1-3,
     num_dihedral/dihedral_type/dihedral_atom1-4, num_improper/
     improper_type/improper_atom1-4, the *_per_atom capacities and
     n*types;
   - Neighbor: bondlist (rows i, j, type), anglelist, dihedrallist,
     improperlist (rows of NATOM local indices, then the type) and their
     lengths, as filled by the NTopo*::build() classes;
   - the storage rule of read_data and of those builders: with newton_bond
     on a bond is stored by one of its atoms and an angle, dihedral or
     improper by its 2nd atom (atom2); with newton_bond off by every atom
     of it.  A topology-list entry comes from the slot of its storage atom:
     the row's first atom for bonds; the 2nd atom (newton_bond on) or the
     smallest local index of the row (off: NTopo*Partial/All add an entry
     only from the atom i with i <= every index of the entry) otherwise.

   The configuration kinds (angle, dihedral, improper: the ones with
   reference values, fix_fam_reference.h) come first, so per-configuration
   arrays of length NCONF are indexed by the kind itself.
------------------------------------------------------------------------- */

#ifndef LMP_FAM_KINDS_H
#define LMP_FAM_KINDS_H

#include "atom.h"
#include "force.h"
#include "neighbor.h"

namespace LAMMPS_NS {
namespace FAMKinds {

enum Kind { ANGLE = 0, DIHEDRAL = 1, IMPROPER = 2, BOND = 3 };
constexpr int NCONF = 3;    // configuration kinds: ANGLE, DIHEDRAL, IMPROPER
constexpr int NKIND = 4;    // all kinds

constexpr int NATOM[NKIND] = {3, 4, 4, 2};    // atoms per entry
constexpr const char *NAME[NKIND] = {"angle", "dihedral", "improper", "bond"};
// read_data / create_box keyword that raises the per-atom capacity of a kind
constexpr const char *EXTRA[NKIND] = {"extra/angle/per/atom", "extra/dihedral/per/atom",
                                      "extra/improper/per/atom", "extra/bond/per/atom"};

// a patch of a topology list (FAMTopologyLists -> FixFAMReference::patch_list): entries
// [from, from + len) of the old list are entries [to, to + len) of the new one; a new entry
// at index to is stored in slot `slot` of local atom `owner`
struct PatchRun {
  int from, to, len;
};
struct PatchNew {
  int to, owner, slot;
};

// columns of a row of the kind's neighbor topology list: the atoms, then the type
inline int list_width(int k)
{
  return NATOM[k] + 1;
}

// the per-atom topology arrays of a kind: count, types, and the atoms of each slot
// (configurations: atom[0..NATOM-1]; bonds: atom[0] = the partner, the storage atom is
// the atom itself), the per-atom capacity and the number of types
struct Arrays {
  int *num;
  int **type;
  tagint **atom[4];
  int per_atom;
  int ntypes;
};

inline Arrays arrays(const Atom *atom, int k)
{
  Arrays a{nullptr, nullptr, {nullptr, nullptr, nullptr, nullptr}, 0, 0};
  if (k == BOND) {
    a = {atom->num_bond, atom->bond_type, {atom->bond_atom, nullptr, nullptr, nullptr},
         atom->bond_per_atom, atom->nbondtypes};
  } else if (k == ANGLE) {
    a = {atom->num_angle,
         atom->angle_type,
         {atom->angle_atom1, atom->angle_atom2, atom->angle_atom3, nullptr},
         atom->angle_per_atom,
         atom->nangletypes};
  } else if (k == DIHEDRAL) {
    a = {atom->num_dihedral,
         atom->dihedral_type,
         {atom->dihedral_atom1, atom->dihedral_atom2, atom->dihedral_atom3, atom->dihedral_atom4},
         atom->dihedral_per_atom,
         atom->ndihedraltypes};
  } else {
    a = {atom->num_improper,
         atom->improper_type,
         {atom->improper_atom1, atom->improper_atom2, atom->improper_atom3, atom->improper_atom4},
         atom->improper_per_atom,
         atom->nimpropertypes};
  }
  return a;
}

// the kind's neighbor topology list (rows of list_width(k) ints) and its length, by reference
// (fix fam/topology points them at patched lists)
inline int **&list(Neighbor *neighbor, int k)
{
  if (k == BOND) return neighbor->bondlist;
  if (k == ANGLE) return neighbor->anglelist;
  if (k == DIHEDRAL) return neighbor->dihedrallist;
  return neighbor->improperlist;
}

inline int &list_length(Neighbor *neighbor, int k)
{
  if (k == BOND) return neighbor->nbondlist;
  if (k == ANGLE) return neighbor->nanglelist;
  if (k == DIHEDRAL) return neighbor->ndihedrallist;
  return neighbor->nimproperlist;
}

// a style of this kind is defined (LAMMPS builds the kind's list only then)
inline bool has_style(const Force *force, int k)
{
  if (k == BOND) return force->bond != nullptr;
  if (k == ANGLE) return force->angle != nullptr;
  if (k == DIHEDRAL) return force->dihedral != nullptr;
  return force->improper != nullptr;
}

// a configuration entry is stored by the atom at position a (0-based) of the entry
inline bool stores(int a, bool newton_bond)
{
  return !newton_bond || a == 1;
}

// the local atom whose slot the topology-list row comes from (see the rule above)
inline int list_owner(int k, const int *row, bool newton_bond)
{
  if (k == BOND) return row[0];
  if (newton_bond) return row[1];
  int o = row[0];
  for (int a = 1; a < NATOM[k]; a++)
    if (row[a] < o) o = row[a];
  return o;
}

}    // namespace FAMKinds
}    // namespace LAMMPS_NS

#endif
