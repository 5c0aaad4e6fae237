/* ----------------------------------------------------------------------
   FAM for LAMMPS: per-interaction reference values (see fix_fam_reference.h).

   Storage: ref[kind][i][m*NVAL+v] and key[kind][i][m] are parallel to
   atom->angle_*[i][m] (dihedral, improper); the key is tag_key() of the
   interaction's tags (64-bit hash, never 0; 0 = unstamped), the exchange and
   restart buffers carry the tags themselves.  Rows are allocated for
   atom->nmax atoms (LAMMPS grows it in chunks of 16384) but initialised only
   when first touched (ensure_row; rowinit per row, also for created atoms and
   copies), so untouched rows, such as those of a created wall, cost no
   resident memory and no clearing time.  A slot whose key differs
   from the atom's current topology tags was moved or replaced by a command
   that does not know about FAM: its values are treated as unset (and
   recaptured); the number of such slots is reported once per neighbor
   build.  A slot with an all-zero key was never stamped (fresh slot, or
   values written through slot_ref()): its values are adopted.
------------------------------------------------------------------------- */

#include "fix_fam_reference.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "update.h"

#include <algorithm>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;
using FAMKinds::PatchNew;
using FAMKinds::PatchRun;

using FAMKinds::NATOM;

constexpr int FixFAMReference::NVAL[];

/* ---------------------------------------------------------------------- */

FixFAMReference::FixFAMReference(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), listslot(nullptr), nlost(0), nmax_fix(0)
{
  if (narg != 3) error->all(FLERR, "Illegal fix FAM/REFERENCE command: takes no arguments");
  if (atom->molecular != Atom::MOLECULAR)
    error->all(FLERR,
               "Fix FAM/REFERENCE (FAM angle/dihedral/improper styles) needs a molecular atom "
               "style with per-atom topology (atom_style template is not supported)");

  restart_peratom = 1;
  create_attribute = 1;
  wd_header = 1;     // data files: "N FAM reference sets" and the "FAM References" section
  wd_section = 1;    // (fix_fam_reference_data.cpp)
  ndata_write = ndata_read = 0;

  listslot = new double **[NKIND];
  for (int k = 0; k < NKIND; k++) {
    maxslot[k] = 0;
    ref[k] = nullptr;
    key[k] = nullptr;
    listslot[k] = nullptr;
    listval[k] = nullptr;
    maxlist[k] = 0;
    listslot2[k] = nullptr;
    listval2[k] = nullptr;
    maxlist2[k] = 0;
    list_ncalls[k] = -1;
    listptr_seen[k] = nullptr;
    nlist_seen[k] = -1;
    stale[k] = 1;
    used[k] = 0;
    for (int v = 0; v < 3; v++) dummy[k][v] = FAM_UNSET;
  }
  for (int k = 0; k < NKIND; k++) maxslot[k] = FAMKinds::arrays(atom, k).per_atom;

  grow_arrays(atom->nmax);    // rows are initialised on first access (ensure_row)
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
}

/* ---------------------------------------------------------------------- */

FixFAMReference::~FixFAMReference()
{
  if (modify->get_fix_by_id(id)) {
    atom->delete_callback(id, Atom::GROW);
    atom->delete_callback(id, Atom::RESTART);
  }
  for (int k = 0; k < NKIND; k++) {
    memory->destroy(ref[k]);
    memory->destroy(key[k]);
    memory->sfree(listslot[k]);
    memory->sfree(listval[k]);
    memory->sfree(listslot2[k]);
    memory->sfree(listval2[k]);
  }
  delete[] listslot;
}

/* ---------------------------------------------------------------------- */

int FixFAMReference::setmask()
{
  return POST_NEIGHBOR | MIN_POST_NEIGHBOR;
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::init()
{
  check_width();
  for (int k = 0; k < NKIND; k++) stale[k] = 1;
  apply_pending();    // values read from a data file (fix_fam_reference_data.cpp)
  // write_data calls init() on every rank before rank 0 writes the header
  ndata_write = count_data_lines();
  count_data_extra();
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::setup_post_neighbor()
{
  post_neighbor();
}

/* ----------------------------------------------------------------------
   rebuild the caches of the kinds a FAM style reads and report slots whose
   key did not match
------------------------------------------------------------------------- */

void FixFAMReference::post_neighbor()
{
  for (int k = 0; k < NKIND; k++)
    if (used[k] && maxslot[k] > 0) build_list(k);

  bigint all = 0;
  MPI_Allreduce(&nlost, &all, 1, MPI_LMP_BIGINT, MPI_SUM, world);
  nlost = 0;
  if (all && comm->me == 0)
    error->warning(FLERR,
                   "Fix FAM/REFERENCE: {} stored FAM reference value set(s) did not match the "
                   "current topology (changed by a command that does not know FAM); they are "
                   "recaptured from the current geometry",
                   all);
}

/* ---------------------------------------------------------------------- */

FixFAMReference *FixFAMReference::get_instance(LAMMPS *lmp)
{
  Fix *f = lmp->modify->get_fix_by_id("FAM_REFERENCE");
  if (!f) f = lmp->modify->add_fix("FAM_REFERENCE all FAM/REFERENCE");
  auto *r = dynamic_cast<FixFAMReference *>(f);
  if (!r)
    lmp->error->all(FLERR, "Fix ID FAM_REFERENCE is reserved for the FAM reference-value store");
  return r;
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::ensure_list(int kind)
{
  used[kind] = 1;
  int nlist, **list;
  list_info(kind, nlist, list);
  if (stale[kind] || list_ncalls[kind] != neighbor->ncalls || listptr_seen[kind] != list ||
      nlist_seen[kind] != nlist)
    build_list(kind);
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::invalidate_lists()
{
  for (int k = 0; k < NKIND; k++) stale[k] = 1;
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::patch_list(int kind, int **oldlist, int nold,
                                 const std::vector<PatchRun> &runs,
                                 const std::vector<PatchNew> &news)
{
  if (!used[kind] || maxslot[kind] <= 0) return;
  if (stale[kind] || list_ncalls[kind] != neighbor->ncalls || listptr_seen[kind] != oldlist ||
      nlist_seen[kind] != nold) {
    stale[kind] = 1;
    return;
  }
  int nlist, **list;
  list_info(kind, nlist, list);
  const int na = NATOM[kind];
  const int nv = NVAL[kind];
  tagint *tag = atom->tag;
  if (nlist > maxlist2[kind]) {
    maxlist2[kind] = nlist + nlist / 4 + 16;
    listslot2[kind] = (double **) memory->srealloc(
        listslot2[kind], sizeof(double *) * maxlist2[kind], "fam/reference:listslot");
    listval2[kind] = (double *) memory->srealloc(
        listval2[kind], sizeof(double) * maxlist2[kind] * nv, "fam/reference:listval");
  }
  double **slot2 = listslot2[kind];
  double *val2 = listval2[kind];
  // kept entries: their slots and cached values, run by run
  for (const PatchRun &r : runs) {
    memcpy(slot2 + r.to, listslot[kind] + r.from, sizeof(double *) * r.len);
    memcpy(val2 + (bigint) r.to * nv, listval[kind] + (bigint) r.from * nv,
           sizeof(double) * r.len * nv);
  }
  // a new entry: the same bookkeeping as build_list() for its slot, values from the slot
  for (const PatchNew &q : news) {
    tagint tags[4];
    for (int a = 0; a < na; a++) tags[a] = tag[list[q.to][a]];
    slot2[q.to] = entry_ref(kind, q.owner, q.slot, tags);
    for (int v = 0; v < nv; v++) val2[(bigint) q.to * nv + v] = slot2[q.to][v];
  }
  std::swap(listslot[kind], listslot2[kind]);
  std::swap(listval[kind], listval2[kind]);
  std::swap(maxlist[kind], maxlist2[kind]);
  list_ncalls[kind] = neighbor->ncalls;
  listptr_seen[kind] = list;
  nlist_seen[kind] = nlist;
  stale[kind] = 0;
}

/* ----------------------------------------------------------------------
   store values for entry n in every local copy of the interaction
------------------------------------------------------------------------- */

void FixFAMReference::capture(int kind, int n, const double *values)
{
  const int nv = NVAL[kind];
  const int na = NATOM[kind];
  int nlist, **list;
  list_info(kind, nlist, list);
  if (n < 0 || n >= nlist) error->one(FLERR, "Fix FAM/REFERENCE: capture of a bad list entry");

  double *r = listslot[kind][n];
  if (r == dummy[kind]) return;
  double *cached = listval[kind] + (bigint) n * nv;
  for (int v = 0; v < nv; v++) cached[v] = values[v];
  if (force->newton_bond) {
    for (int v = 0; v < nv; v++) r[v] = values[v];
    return;
  }

  // newton_bond off: every local atom of the interaction stores a copy
  const int nlocal = atom->nlocal;
  tagint tags[4];
  for (int a = 0; a < na; a++) tags[a] = atom->tag[list[n][a]];
  for (int a = 0; a < na; a++) {
    const int i = list[n][a];
    if (i >= nlocal) continue;
    const int m = find_slot(kind, i, tags);
    if (m < 0) continue;
    ensure_row(i);
    double *r = &ref[kind][i][m * nv];
    for (int v = 0; v < nv; v++) r[v] = values[v];
    key[kind][i][m] = tag_key(tags, na);
  }
}

/* ---------------------------------------------------------------------- */

double *FixFAMReference::slot_ref(int kind, int i, int m)
{
  if (m < 0 || m >= maxslot[kind] || i < 0 || i >= atom->nmax)
    error->one(FLERR, "Fix FAM/REFERENCE: {} slot {} of atom index {} out of range",
               FAMKinds::NAME[kind], m, i);
  ensure_row(i);
  return &ref[kind][i][m * NVAL[kind]];
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::set_slot(int kind, int i, int m, const double *values)
{
  double *r = slot_ref(kind, i, m);
  for (int v = 0; v < NVAL[kind]; v++) r[v] = values[v];
  int *num, **type;
  tagint **at[4];
  topo_arrays(kind, num, type, at);
  tagint tags[4];
  for (int a = 0; a < NATOM[kind]; a++) tags[a] = at[a][i][m];
  key[kind][i][m] = tag_key(tags, NATOM[kind]);
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::clear_slot(int kind, int i, int m)
{
  double *r = slot_ref(kind, i, m);
  for (int v = 0; v < NVAL[kind]; v++) r[v] = FAM_UNSET;
  key[kind][i][m] = 0;
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::copy_slot(int kind, int i, int from, int to)
{
  if (from == to) return;
  double *rf = slot_ref(kind, i, from);
  double *rt = slot_ref(kind, i, to);
  for (int v = 0; v < NVAL[kind]; v++) rt[v] = rf[v];
  key[kind][i][to] = key[kind][i][from];
}

/* ---------------------------------------------------------------------- */

double *FixFAMReference::find_ref(int kind, const int *atoms)
{
  const int nlocal = atom->nlocal;
  const int na = NATOM[kind];
  tagint tags[4];
  for (int a = 0; a < na; a++) {
    if (atoms[a] < 0 || atoms[a] >= atom->nlocal + atom->nghost) return nullptr;
    tags[a] = atom->tag[atoms[a]];
  }
  for (int a = 0; a < na; a++) {
    const int i = atoms[a];
    if (i >= nlocal) continue;
    if (!FAMKinds::stores(a, force->newton_bond)) continue;
    const int m = find_slot(kind, i, tags);
    if (m < 0) continue;
    ensure_row(i);
    const bigint kk = key[kind][i][m];
    if (kk == 0 || kk == tag_key(tags, na)) return &ref[kind][i][m * NVAL[kind]];
    return dummy[kind];
  }
  return nullptr;
}

/* ---------------------------------------------------------------------- */

double FixFAMReference::memory_usage()
{
  double bytes = 0.0;
  for (int k = 0; k < NKIND; k++) {
    bytes += (double) nmax_fix * maxslot[k] *
        (NVAL[k] * sizeof(double) + sizeof(bigint));
    bytes += (double) (maxlist[k] + maxlist2[k]) * (sizeof(double *) + NVAL[k] * sizeof(double));
  }
  return bytes;
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::grow_arrays(int nmax)
{
  for (int k = 0; k < NKIND; k++) {
    if (maxslot[k] <= 0) continue;
    memory->grow(ref[k], nmax, maxslot[k] * NVAL[k], "fam/reference:ref");
    memory->grow(key[k], nmax, maxslot[k], "fam/reference:key");
    stale[k] = 1;    // cached pointers may have moved
  }
  nmax_fix = nmax;
  rowinit.resize(nmax, 0);
}

/* ----------------------------------------------------------------------
   lazy initialisation (ensure_row, fix_fam_reference.h): a row gets all
   values UNSET and keys 0 when it is first accessed
------------------------------------------------------------------------- */

void FixFAMReference::clear_row(int i)
{
  for (int k = 0; k < NKIND; k++) {
    if (maxslot[k] <= 0) continue;
    double *r = ref[k][i];
    for (int v = 0; v < maxslot[k] * NVAL[k]; v++) r[v] = FAM_UNSET;
    memset(key[k][i], 0, sizeof(bigint) * maxslot[k]);
  }
}

/* ----------------------------------------------------------------------
   key of an interaction: 64-bit hash of its tags in order (never 0)
------------------------------------------------------------------------- */

bigint FixFAMReference::tag_key(const tagint *tags, int na)
{
  uint64_t h = 0x9E3779B97F4A7C15ULL ^ (uint64_t) na;
  for (int a = 0; a < na; a++) {
    uint64_t z = h + (uint64_t) (int64_t) tags[a] + 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    h = z ^ (z >> 31);
  }
  if (h == 0) h = 1;
  return (bigint) h;
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int k = 0; k < NKIND; k++) stale[k] = 1;
  rowinit[j] = rowinit[i];
  if (!rowinit[i]) return;    // an uninitialised row copies as one
  for (int k = 0; k < NKIND; k++) {
    if (maxslot[k] <= 0) continue;
    memcpy(ref[k][j], ref[k][i], sizeof(double) * maxslot[k] * NVAL[k]);
    memcpy(key[k][j], key[k][i], sizeof(bigint) * maxslot[k]);
    stale[k] = 1;
  }
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::set_arrays(int i)
{
  rowinit[i] = 0;    // all UNSET, on first access
}

/* ----------------------------------------------------------------------
   per-atom buffer layout (exchange and restart, after restart's length):
   for each kind: n = used slots, then n x (NVAL values, NATOM key tags)
------------------------------------------------------------------------- */

int FixFAMReference::pack_exchange(int i, double *buf)
{
  ensure_row(i);
  int n = 0;
  for (int k = 0; k < NKIND; k++) {
    int *num, **type;
    tagint **at[4];
    int ns = 0;
    if (maxslot[k] > 0) {
      topo_arrays(k, num, type, at);
      ns = num[i];
      if (ns > maxslot[k]) ns = maxslot[k];
    }
    buf[n++] = ns;
    for (int m = 0; m < ns; m++) {
      for (int v = 0; v < NVAL[k]; v++) buf[n++] = ref[k][i][m * NVAL[k] + v];
      // the key as tags: the slot's current tags if the key matches them, all 0 if
      // unstamped, else tags that cannot match (stale slot: recaptured after unpacking)
      tagint tags[4];
      const bigint kk = key[k][i][m];
      for (int a = 0; a < NATOM[k]; a++) tags[a] = kk ? at[a][i][m] : 0;
      if (kk && kk != tag_key(tags, NATOM[k])) tags[0] = -1;
      for (int a = 0; a < NATOM[k]; a++) buf[n++] = ubuf(tags[a]).d;
    }
  }
  return n;
}

/* ---------------------------------------------------------------------- */

int FixFAMReference::unpack_exchange(int nlocal, double *buf)
{
  int n = 0;
  rowinit[nlocal] = 0;
  ensure_row(nlocal);    // all UNSET now: the buffer's slots are written into it
  for (int k = 0; k < NKIND; k++) {
    const int ns = static_cast<int>(buf[n++]);
    for (int m = 0; m < ns; m++) {
      const bool keep = m < maxslot[k];
      for (int v = 0; v < NVAL[k]; v++, n++)
        if (keep) ref[k][nlocal][m * NVAL[k] + v] = buf[n];
      tagint tags[4];
      bool zero = true;
      for (int a = 0; a < NATOM[k]; a++, n++) {
        tags[a] = (tagint) ubuf(buf[n]).i;
        if (tags[a] != 0) zero = false;
      }
      if (keep) key[k][nlocal][m] = zero ? 0 : tag_key(tags, NATOM[k]);
    }
    if (maxslot[k] > 0) stale[k] = 1;
  }
  return n;
}

/* ---------------------------------------------------------------------- */

int FixFAMReference::pack_restart(int i, double *buf)
{
  const int n = pack_exchange(i, &buf[1]) + 1;
  buf[0] = n;
  return n;
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  unpack_exchange(nlocal, &extra[nlocal][m]);
}

/* ---------------------------------------------------------------------- */

int FixFAMReference::size_restart(int i)
{
  int n = 1;
  for (int k = 0; k < NKIND; k++) {
    n++;
    if (maxslot[k] <= 0) continue;
    int *num, **type;
    tagint **at[4];
    topo_arrays(k, num, type, at);
    int ns = num[i];
    if (ns > maxslot[k]) ns = maxslot[k];
    n += ns * (NVAL[k] + NATOM[k]);
  }
  return n;
}

/* ---------------------------------------------------------------------- */

int FixFAMReference::maxsize_restart()
{
  int n = 1;
  for (int k = 0; k < NKIND; k++) n += 1 + maxslot[k] * (NVAL[k] + NATOM[k]);
  return n;
}

/* ----------------------------------------------------------------------
   private helpers
------------------------------------------------------------------------- */

void FixFAMReference::topo_arrays(int kind, int *&num, int **&type, tagint ***at)
{
  const FAMKinds::Arrays arr = FAMKinds::arrays(atom, kind);
  num = arr.num;
  type = arr.type;
  for (int a = 0; a < 4; a++) at[a] = arr.atom[a];
}

/* ---------------------------------------------------------------------- */

void FixFAMReference::list_info(int kind, int &nlist, int **&list)
{
  nlist = FAMKinds::list_length(neighbor, kind);
  list = FAMKinds::list(neighbor, kind);
}

/* ----------------------------------------------------------------------
   slot of local atom i holding the interaction with these tags (in order),
   -1 if none.  The search starts at slot start and wraps around: the
   topology lists visit an atom's slots in order, so build_list starts each
   search after the slot it found last on the same atom (O(slots) per atom
   instead of O(slots^2)); start = 0 is the plain search
------------------------------------------------------------------------- */

int FixFAMReference::find_slot(int kind, int i, const tagint *tags, int start)
{
  if (maxslot[kind] <= 0) return -1;
  int *num, **type;
  tagint **at[4];
  topo_arrays(kind, num, type, at);
  const int na = NATOM[kind];
  const int ns = num[i] < maxslot[kind] ? num[i] : maxslot[kind];
  if (start < 0 || start >= ns) start = 0;
  for (int k = 0; k < ns; k++) {
    int m = start + k;
    if (m >= ns) m -= ns;
    if (type[i][m] <= 0) continue;
    int a = 0;
    while (a < na && at[a][i][m] == tags[a]) a++;
    if (a == na) return m;
  }
  return -1;
}

/* ----------------------------------------------------------------------
   the per-atom slot count may have grown (e.g. read_data extra/...): widen
------------------------------------------------------------------------- */

void FixFAMReference::check_width()
{
  for (int k = 0; k < NKIND; k++) {
    const int want_k = FAMKinds::arrays(atom, k).per_atom;
    if (want_k <= maxslot[k]) continue;
    const int nv = NVAL[k], na = NATOM[k];
    (void) na;
    double **nref = nullptr;
    bigint **nkey = nullptr;
    memory->create(nref, nmax_fix > 0 ? nmax_fix : 1, want_k * nv, "fam/reference:ref");
    memory->create(nkey, nmax_fix > 0 ? nmax_fix : 1, want_k, "fam/reference:key");
    for (int i = 0; i < nmax_fix; i++) {    // uninitialised rows are cleared on first access
      if (!rowinit[i]) continue;
      for (int v = 0; v < want_k * nv; v++)
        nref[i][v] = v < maxslot[k] * nv ? ref[k][i][v] : FAM_UNSET;
      for (int m = 0; m < want_k; m++) nkey[i][m] = m < maxslot[k] ? key[k][i][m] : 0;
    }
    memory->destroy(ref[k]);
    memory->destroy(key[k]);
    ref[k] = nref;
    key[k] = nkey;
    maxslot[k] = want_k;
    stale[k] = 1;
  }
}

/* ---------------------------------------------------------------------- */

double *FixFAMReference::entry_ref(int kind, int i, int m, const tagint *tags)
{
  const int nv = NVAL[kind];
  ensure_row(i);
  bigint &kk = key[kind][i][m];
  double *r = &ref[kind][i][m * nv];
  const bigint want = tag_key(tags, NATOM[kind]);
  if (kk != want) {
    if (kk != 0) {
      nlost++;
      for (int v = 0; v < nv; v++) r[v] = FAM_UNSET;
    }
    kk = want;
  }
  return r;
}

void FixFAMReference::grow_listref(int kind, int nlist)
{
  if (nlist <= maxlist[kind]) return;
  maxlist[kind] = nlist + nlist / 4 + 16;
  listslot[kind] = (double **) memory->srealloc(
      listslot[kind], sizeof(double *) * maxlist[kind], "fam/reference:listslot");
  listval[kind] = (double *) memory->srealloc(
      listval[kind], sizeof(double) * maxlist[kind] * NVAL[kind], "fam/reference:listval");
}

// the cache of the first nlist entries from their slots (after every build or patch)
void FixFAMReference::fill_listval(int kind, int nlist)
{
  const int nv = NVAL[kind];
  double **lslot = listslot[kind];
  double *val = listval[kind];
  for (int n = 0; n < nlist; n++)
    for (int v = 0; v < nv; v++) val[(bigint) n * nv + v] = lslot[n][v];
}

/* ----------------------------------------------------------------------
   cache: listval[kind] + n * NVAL = values of entry n of the neighbor
   topology list (a contiguous copy; listslot[kind][n] -> their slot).
   Storage atom of an entry: FAMKinds::list_owner() (fam_kinds.h).
------------------------------------------------------------------------- */

void FixFAMReference::build_list(int kind)
{
  check_width();
  int nlist, **list;
  list_info(kind, nlist, list);
  const int na = NATOM[kind];
  const int nlocal = atom->nlocal;
  const int newton_bond = force->newton_bond;
  tagint *tag = atom->tag;

  grow_listref(kind, nlist);

  tagint tags[4];
  int last_owner = -1, last_m = -1;
  for (int n = 0; n < nlist; n++) {
    const int owner = FAMKinds::list_owner(kind, list[n], newton_bond);
    for (int a = 0; a < na; a++) tags[a] = tag[list[n][a]];
    const int m = (owner >= 0 && owner < nlocal)
        ? find_slot(kind, owner, tags, owner == last_owner ? last_m + 1 : 0)
        : -1;
    last_owner = owner;
    last_m = m;
    if (m < 0)
      error->one(FLERR,
                 "Fix FAM/REFERENCE: {} entry {} (atom IDs {} {} {}) has no storage slot on its "
                 "owning atom (unsupported topology layout)",
                 FAMKinds::NAME[kind], n, tags[0], tags[1], tags[2]);
    listslot[kind][n] = entry_ref(kind, owner, m, tags);
  }
  fill_listval(kind, nlist);

  list_ncalls[kind] = neighbor->ncalls;
  listptr_seen[kind] = list;
  nlist_seen[kind] = nlist;
  stale[kind] = 0;
}
