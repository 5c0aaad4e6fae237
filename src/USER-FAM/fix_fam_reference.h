/* -*- c++ -*- ----------------------------------------------------------
   FAM for LAMMPS: per-interaction reference values.

   Internal fix (ID "FAM_REFERENCE", style FAM/REFERENCE) created on demand
   by the FAM angle/dihedral/improper styles and by fix fam/topology, or
   before the box by the command fam_read_data (data files: section "FAM
   References", fix_fam_reference_data.cpp).  It
   owns, for every local atom i and every topology slot m of that atom
   (parallel to atom->angle_type[i][m], atom->dihedral_type[i][m],
   atom->improper_type[i][m]), the reference values of that interaction:

     ANGLE    : [0] cos(theta0)   [1] r0_ik (Urey-Bradley rest length)
     DIHEDRAL : [0] cos(phi0)
     IMPROPER : [0..2] cos(xi0) of the three out-of-plane choices, in the
                order of fam_geometry.h (term t has out-of-plane atom 4-t:
                t=0 -> 4th atom, t=1 -> 3rd atom, t=2 -> 2nd atom)

   and, with each slot, a key of the atom tags of the interaction it was
   set for (a 64-bit hash of the tags in order, 0 = never stamped; the
   exchange/restart buffers carry the tags themselves).  A value equal to FAM_UNSET (-2, no cosine and no distance
   can take it) means "not yet captured": 0 is a legal value.

   Values live with the atoms that store the interaction in LAMMPS
   (atom2 with newton_bond on, every atom of it with newton_bond off), so
   they migrate with pack_exchange/unpack_exchange and survive
   write_restart/read_restart (restart_peratom) without communication.

   Styles read them through a per-neighbor-list cache: after every
   neighbor list build, list_vals(kind) + n * NVAL[kind] holds the values of
   entry n of neighbor->anglelist / dihedrallist / improperlist, a
   contiguous array in list order (a copy of the slot values: the force
   loops stream it instead of touching one per-atom row of maxslot*NVAL
   values per atom, whose stride grows with the extra/.../per/atom
   capacity; capture() writes the copy and the slot).

   For a fix that creates interactions (fix fam/topology):
   - get the instance with get_instance(lmp) in post_constructor() or
     init_style(), never later than the styles' init (Modify::init() drops
     restart data);
   - write the new interaction into atom->angle_*[i][m] (etc.) FIRST, then
     call set_slot(kind, i, m, values): it copies NVAL values and stamps the
     key from those arrays.  With newton_bond off call it for every local
     atom i that stores the interaction.  Values from fam_geometry.h
     (angle_reference, dihedral_reference, improper_reference) with the
     atoms' closest images; FAM_UNSET for terms that are not defined.
   - when compacting slots use copy_slot(kind, i, from, to), and
     clear_slot() for slots that are no longer used;
   - then trigger a full reneighbor (next_reneighbor = ntimestep) or call
     invalidate_lists() if only neighbor->build_topology() is rerun.
   A slot whose key does not match its atom's topology arrays (changed by a
   command that does not know FAM) is treated as unset (counted, warned).
------------------------------------------------------------------------- */

#ifdef FIX_CLASS
// clang-format off
FixStyle(FAM/REFERENCE,FixFAMReference);
// clang-format on
#else

#ifndef LMP_FIX_FAM_REFERENCE_H
#define LMP_FIX_FAM_REFERENCE_H

#include "fam_kinds.h"
#include "fix.h"

#include <vector>

namespace LAMMPS_NS {

static constexpr double FAM_UNSET = -2.0;

class FixFAMReference : public Fix {
 public:
  // kinds: FAMKinds::ANGLE, DIHEDRAL, IMPROPER (fam_kinds.h), the first NKIND kinds
  static constexpr int NKIND = FAMKinds::NCONF;
  static constexpr int NVAL[NKIND] = {2, 1, 3};     // values per interaction

  FixFAMReference(class LAMMPS *, int, char **);
  ~FixFAMReference() override;
  int setmask() override;
  void init() override;
  void setup_post_neighbor() override;
  void post_neighbor() override;
  void min_post_neighbor() override { post_neighbor(); }

  // find the instance with ID FAM_REFERENCE or create it (call from init_style/init)
  static FixFAMReference *get_instance(class LAMMPS *);

  // --- per-neighbor-list access for the styles (hot path) -----------------
  // rebuild the cache of this kind if the neighbor lists were rebuilt since
  void ensure_list(int kind);
  // NVAL[kind] values of entry n of the kind's neighbor topology list
  double *list_ref(int kind, int n) { return listval[kind] + (bigint) n * NVAL[kind]; }
  // the whole cache of a kind, entry n at n * NVAL[kind] (valid until the next
  // ensure_list/build_list/patch_list): hoisted by the styles out of their interaction loops
  const double *list_vals(int kind) const { return listval[kind]; }
  // store captured values for entry n in every local copy of the interaction
  void capture(int kind, int n, const double *values);

  // --- per-slot access for fix fam/topology ---------------------------------
  // slot m of local atom i; set_slot stamps the key from the atom's topology arrays
  double *slot_ref(int kind, int i, int m);
  void set_slot(int kind, int i, int m, const double *values);
  void clear_slot(int kind, int i, int m);               // all values FAM_UNSET
  void copy_slot(int kind, int i, int from, int to);     // when compacting slots
  int nslots(int kind) const { return maxslot[kind]; }
  // force a rebuild of the list caches at the next ensure_list() (call after changing
  // topology and rebuilding neighbor->*list without a full neighbor build)
  void invalidate_lists();
  // fix fam/topology replaced the entries of some storage atoms in the kind's topology list
  // (now neighbor->*list; the result equals what neighbor->build_topology() gives, in its
  // order): runs are entries copied from the previous list oldlist/nold (their cache entries
  // are kept), news the new entries with their storage slots (fam_kinds.h).  The cache
  // follows by copying the runs, without a search over all entries; a cache that was not
  // current for oldlist is rebuilt at the next ensure_list() instead.
  void patch_list(int kind, int **oldlist, int nold, const std::vector<FAMKinds::PatchRun> &runs,
                  const std::vector<FAMKinds::PatchNew> &news);
  // values of the interaction whose local atom indices are atoms[0..NATOM-1] (list order),
  // or nullptr if no local copy exists (not hot: searches the storage atom's slots)
  double *find_ref(int kind, const int *atoms);

  // the per-atom topology arrays of a kind (num_*, *_type, *_atom1..4; atoms[3] = nullptr
  // for angles): FAMKinds::arrays()
  void topo_arrays(int kind, int *&num, int **&type, tagint ***atoms);

  // --- Fix per-atom storage hooks ---------------------------------------------
  double memory_usage() override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  // --- data files (fix_fam_reference_data.cpp): the "FAM References" section, one line per
  // interaction keyed by its atom IDs; the header line "N FAM reference sets" gives N -----
  void write_data_header(FILE *, int) override;
  void write_data_section_size(int, int &, int &) override;
  void write_data_section_pack(int, double **) override;
  void write_data_section_keyword(int, FILE *) override;
  void write_data_section(int, FILE *, int, double **, int) override;
  void read_data_header(char *) override;
  void read_data_section(char *, int, char *, tagint) override;
  bigint read_data_skip_lines(char *) override;
  static constexpr const char *DATA_HEADER = "FAM reference sets";
  static constexpr const char *DATA_SECTION = "FAM References";

  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;

 private:
  int maxslot[NKIND];        // slots per atom (angle_per_atom, ...)
  double **ref[NKIND];       // ref[kind][i][m*NVAL+v]
  bigint **key[NKIND];       // key[kind][i][m]: tag_key() of the interaction's tags, 0 = unstamped
  double ***listslot;        // listslot[kind][n] -> &ref[kind][owner][slot*NVAL] (its storage)
  double *listval[NKIND];    // the values of the entries, contiguous in list order
  int maxlist[NKIND];
  double **listslot2[NKIND]; // patch_list() writes the patched cache here, then swaps
  double *listval2[NKIND];
  int maxlist2[NKIND];
  bigint list_ncalls[NKIND]; // neighbor->ncalls at the last cache build
  bigint nlost;              // interactions whose key did not match (recaptured)
  double dummy[NKIND][3];    // all-UNSET values for entries without storage
  int **listptr_seen[NKIND]; // neighbor list array the cache was built for
  int nlist_seen[NKIND];     // its length
  int stale[NKIND];          // 1: rebuild at the next ensure_list()
  int used[NKIND];           // 1: a style reads this kind (cache kept up to date)
  int nmax_fix;              // rows allocated in ref[]/key[]
  std::vector<char> rowinit; // 1: row initialised; 0: all UNSET on first access (ensure_row)
  bigint ndata_write;        // data file: interactions written (global, counted in init())
  bigint ndata_read;         // data file: lines announced by the header line
  int data_writes(int kind, int i, int m);    // slot m of atom i is written (once per interaction)
  bigint count_data_lines();                  // global number of lines write_data writes
  int local_data_lines();                     // this rank's share of them
  int data_extra[5];         // data file: spare bond/angle/dihedral/improper/special capacity
  void count_data_extra();   // per atom beyond the largest count (header lines, in init())
  // lines of a data file's section: read_data reads fix sections before the topology, so
  // they are kept (on every rank) and applied to the slots of the local atoms in init()
  struct DataRef {
    int kind;
    tagint tags[4];
    double vals[3];
  };
  std::vector<DataRef> pending;
  void apply_pending();

  void build_list(int kind);
  // values of slot m of local atom i for a list entry with these tags: rows initialised on
  // first use, a stale key (changed by a command that does not know FAM) counted and reset
  double *entry_ref(int kind, int i, int m, const tagint *tags);
  void grow_listref(int kind, int nlist);
  void fill_listval(int kind, int nlist);    // listval <- the slots
  // row i all UNSET with keys 0 unless initialised (lazy: a created wall costs no rows)
  void ensure_row(int i)
  {
    if (!rowinit[i]) {
      clear_row(i);
      rowinit[i] = 1;
    }
  }
  void clear_row(int i);
  static bigint tag_key(const tagint *tags, int na);
  void check_width();
  int find_slot(int kind, int i, const tagint *tags, int start = 0);
  void list_info(int kind, int &nlist, int **&list);    // FAMKinds::list()
};

}    // namespace LAMMPS_NS

#endif
#endif
