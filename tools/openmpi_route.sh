#!/usr/bin/env bash
# The Open MPI route of FAM for LAMMPS: LAMMPS 4Feb2025 from Debian's source
# package, built with CMake against Debian's Open MPI, installed into its own environment
# OUTSIDE the checkout, with the FAM plugin built from the same src/USER-FAM sources
# (top-level CMakeLists.txt, FAM_LAMMPS=tree).
#
#   bash tools/openmpi_route.sh [CHECKOUT]          # CHECKOUT defaults to this script's repo
#   . "${FAM_CACHE:-$HOME/.cache/fam}/openmpi/env/bin/activate"
#   mpirun -np 2 lmp -in inputs/impact.in -var U 50
#
# Cache root R=${FAM_CACHE:-$HOME/.cache/fam}/openmpi:
#   R/apt      private apt configuration and lists (the machine's apt setup is not changed)
#   R/src      Debian's lammps source package, unpacked (R/src/lammps-<upstream version>)
#   R/build    the LAMMPS CMake build
#   R/env      venv: lmp, liblammps.so, the lammps module, numpy/scipy/networkx/MDAnalysis/
#              pytest, mpi4py built from source against Open MPI, fam (editable), and
#              lib/fam-plugins/famplugin.so; bin/activate sets LAMMPS_PLUGIN_PATH
#   R/plugin-* the FAM plugin's CMake build, one per checkout
# Every step is guarded by a stamp (a hash of its inputs); a rerun with nothing changed takes
# seconds, and the plugin is rebuilt when src/USER-FAM or CMakeLists.txt changes.
#
# Environment knobs:
#   FAM_CACHE            cache root (default $HOME/.cache/fam)
#   FAM_SKIP_APT=1       do not apt-get install build dependencies (they must be present)
#   FAM_LAMMPS_SUITE     Debian suite of the source package (default trixie)
#   FAM_LAMMPS_VERSION   expected upstream version (default 20250204, i.e. 4Feb2025)
#   FAM_LAMMPS_PACKAGES  extra LAMMPS packages, e.g. "EXTRA-MOLECULE EXTRA-DUMP"
#   FAM_BUILTIN=1        also build a second lmp with FAM compiled in (R/build-builtin,
#                        installed as R/env/bin/lmp_fam); not needed by the tests
#   FAM_JOBS             parallel build jobs (default nproc)
set -euo pipefail
{ # the whole script is one block, read before it runs (safe to edit while it runs)
ROOT="$(cd "${1:-$(dirname "${BASH_SOURCE[0]}")/..}" && pwd)"
CACHE="${FAM_CACHE:-$HOME/.cache/fam}/openmpi"
SUITE="${FAM_LAMMPS_SUITE:-trixie}"
WANT_VERSION="${FAM_LAMMPS_VERSION:-20250204}"
JOBS="${FAM_JOBS:-$(nproc)}"
APTDIR="$CACHE/apt"
SRCROOT="$CACHE/src"
BUILD="$CACHE/build"
ENVDIR="$CACHE/env"
log() { printf '[openmpi-route] %s\n' "$*" >&2; }
die() { printf '[openmpi-route] ERROR: %s\n' "$*" >&2; exit 1; }
hash_of() { cat "$@" | sha256sum | cut -d" " -f1; }  # contents only (not paths)
hash_str() { printf '%s' "$1" | sha256sum | cut -d' ' -f1; }
stamp_ok() { [ -f "$1" ] && [ "$(cat "$1")" = "$2" ]; }

mkdir -p "$CACHE"
exec 9>"$CACHE/.lock"
flock 9  # concurrent runs on one cache build one at a time
t_start=$(date +%s)

# ---------------------------------------------------------------- 1. build dependencies
DEPS=(cmake make g++ libopenmpi-dev openmpi-bin dpkg-dev python3-venv python3-dev pkg-config)
missing=()
for p in "${DEPS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  [ "${FAM_SKIP_APT:-0}" = 1 ] && die "missing build dependencies: ${missing[*]}"
  log "installing build dependencies: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
fi
command -v mpicc >/dev/null && mpicc -showme:version >/dev/null 2>&1 \
  || die "mpicc is not Open MPI's (mpicc -showme:version failed); check update-alternatives mpi"

# ---------------------------------------------------------------- 2. Debian's source package
# A deb-src entry for $SUITE derived from the machine's own Debian entry (its URIs and
# keyring), used through a private apt configuration only.
derive_deb_src() {
  local f uris="" signed=""
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    # deb822 stanzas: take the URIs/Signed-By of stanzas with Types deb whose suites are
    # not the security archive (that one has no plain $SUITE)
    eval "$(awk '
      function flush() {
        if (types ~ /(^| )deb( |$)/ && suites !~ /security/ && uris != "")
          printf "uris=\"$uris %s\"; if [ -z \"$signed\" ]; then signed=\"%s\"; fi;\n", uris, signed
        types=""; suites=""; uris=""; signed=""
      }
      /^[[:space:]]*$/ { flush(); next }
      /^[[:space:]]*#/ { next }
      /^Types:/    { sub(/^Types:[[:space:]]*/, "");    types=$0 }
      /^Suites:/   { sub(/^Suites:[[:space:]]*/, "");   suites=$0 }
      /^URIs:/     { sub(/^URIs:[[:space:]]*/, "");     uris=$0 }
      /^Signed-By:/{ sub(/^Signed-By:[[:space:]]*/, ""); signed=$0 }
      END { flush() }' "$f")"
  done
  if [ -z "$uris" ] && [ -f /etc/apt/sources.list ]; then
    # one-line format: deb [opts] URI suite components
    uris="$(awk '$1=="deb" { i=2; if ($2 ~ /^\[/) { while ($i !~ /\]$/) i++; i++ }
                 if ($(i+1) !~ /security/) print $i }' /etc/apt/sources.list | sort -u | tr '\n' ' ')"
  fi
  [ -n "$uris" ] || die "no Debian 'deb' entry found in /etc/apt/sources.list{,.d/*.sources}"
  [ -n "$signed" ] || signed=/usr/share/keyrings/debian-archive-keyring.gpg
  printf 'Types: deb-src\nURIs: %s\nSuites: %s\nComponents: main\nSigned-By: %s\n' \
    "$(echo $uris | tr ' ' '\n' | awk '!seen[$0]++' | tr '\n' ' ' | sed 's/ $//')" "$SUITE" "$signed"
}

src_stamp="$SRCROOT/.fam-unpacked"
if ! stamp_ok "$src_stamp" "$SUITE $WANT_VERSION" || [ ! -f "$(cat "$SRCROOT/.fam-tree" 2>/dev/null)/src/lammps.h" ]; then
  log "fetching Debian's lammps source package ($SUITE)"
  rm -rf "$APTDIR" "$SRCROOT"
  mkdir -p "$APTDIR/sources.list.d" "$APTDIR/lists/partial" "$APTDIR/cache/archives/partial" \
    "$APTDIR/preferences.d" "$SRCROOT/dl"
  derive_deb_src > "$APTDIR/sources.list.d/fam-lammps-src.sources"
  : > "$APTDIR/sources.list"
  cat > "$APTDIR/apt.conf" <<EOF
Dir::Etc::sourcelist "$APTDIR/sources.list";
Dir::Etc::sourceparts "$APTDIR/sources.list.d";
Dir::Etc::preferencesparts "$APTDIR/preferences.d";
Dir::State::Lists "$APTDIR/lists";
Dir::Cache "$APTDIR/cache";
Dir::Cache::pkgcache "";
Dir::Cache::srcpkgcache "";
APT::Get::List-Cleanup "false";
EOF
  export APT_CONFIG="$APTDIR/apt.conf"
  apt-get -q update >"$APTDIR/update.log" 2>&1 || { cat "$APTDIR/update.log" >&2; die "apt-get update (private deb-src) failed"; }
  if ! ( cd "$SRCROOT/dl" && apt-get -q source --download-only lammps >"$APTDIR/source.log" 2>&1 ); then
    # Some mirrors/proxies serve the tarballs but not the .dsc. The signed Sources index holds
    # the same control data and checksums: rebuild the .dsc from it (dpkg-source then checks
    # every tarball against the index's SHA-256 and MD5 sums).
    ls "$SRCROOT"/dl/lammps_*.orig.tar.* >/dev/null 2>&1 && ls "$SRCROOT"/dl/lammps_*.debian.tar.* >/dev/null 2>&1 \
      || { cat "$APTDIR/source.log" >&2; die "apt-get source --download-only lammps failed"; }
    log "the .dsc could not be fetched; rebuilding it from the signed Sources index"
    apt-cache showsrc --only-source lammps > "$SRCROOT/dl/Sources.stanza"
    python3 - "$SRCROOT/dl" <<'PY' || die "could not rebuild the .dsc"
import re, sys, pathlib
d = pathlib.Path(sys.argv[1])
text = (d / "Sources.stanza").read_text().split("\n\n")[0]
fields, key = {}, None
for line in text.splitlines():
    if line[:1] in (" ", "\t") and key:
        fields[key] += "\n" + line
    elif ":" in line:
        key, val = line.split(":", 1); fields[key] = val.strip()
def files(k):  # drop the .dsc itself from the checksum lists
    return "\n".join(l for l in fields[k].splitlines() if l.strip() and not l.strip().endswith(".dsc"))
name = f"lammps_{fields['Version'].split(':')[-1]}.dsc"
out = [f"Format: {fields['Format']}", f"Source: {fields['Package']}"]
for k in ("Binary", "Architecture", "Version", "Maintainer", "Homepage", "Standards-Version",
          "Build-Depends"):
    if k in fields: out.append(f"{k}: {fields[k]}")
for k in ("Checksums-Sha256", "Files"):
    out.append(f"{k}:" + ("\n" if not files(k).startswith("\n") else "") + files(k))
(d / name).write_text("\n".join(out) + "\n")
for l in files("Checksums-Sha256").split("\n"):
    if l.strip(): assert (d / l.split()[2]).exists(), l
PY
  fi
  unset APT_CONFIG
  dsc="$(ls "$SRCROOT"/dl/lammps_*.dsc | head -1)"
  upstream="$(sed -n 's/^Version: \(.*\)$/\1/p' "$dsc" | sed 's/^[0-9]*://; s/[+~-].*//')"
  [ "$upstream" = "$WANT_VERSION" ] || die "the $SUITE source package is lammps $upstream, not $WANT_VERSION"
  log "unpacking $(basename "$dsc")"
  # apt verified the files against the signed Sources index; dpkg-source applies Debian's patches
  ( cd "$SRCROOT" && dpkg-source -q -x "$dsc" "lammps-$upstream" >"$SRCROOT/unpack.log" 2>&1 ) \
    || { cat "$SRCROOT/unpack.log" >&2; die "dpkg-source -x failed"; }
  rm -f "$SRCROOT"/lammps_*.orig.tar.*  # dpkg-source's copy of the tarball (dl/ keeps one)
  echo "$SRCROOT/lammps-$upstream" > "$SRCROOT/.fam-tree"
  echo "$SUITE $WANT_VERSION" > "$src_stamp"
fi
TREE="$(cat "$SRCROOT/.fam-tree")"

# The plugin declares its own lammpsplugin_t (the wheel ships no lammpsplugin.h): check at
# compile time that it is the same interface as the tree's src/lammpsplugin.h.
check_dir="$CACHE/plugin-abi-check"; mkdir -p "$check_dir"
cat > "$check_dir/check.cpp" <<EOF
#include <cstddef>
#include <type_traits>
namespace tree {
#include "$TREE/src/lammpsplugin.h"
}
namespace fam {
#include "$ROOT/src/USER-FAM/fam_lammpsplugin.h"
}
using T = tree::lammpsplugin_t;
using F = fam::lammpsplugin_t;
static_assert(std::is_same<tree::lammpsplugin_factory1, fam::lammpsplugin_factory1>::value, "factory1");
static_assert(std::is_same<tree::lammpsplugin_factory2, fam::lammpsplugin_factory2>::value, "factory2");
static_assert(std::is_same<tree::lammpsplugin_initfunc, fam::lammpsplugin_initfunc>::value, "initfunc");
static_assert(std::is_same<decltype(&tree::lammpsplugin_init), decltype(&fam::lammpsplugin_init)>::value, "init");
static_assert(sizeof(T) == sizeof(F) && alignof(T) == alignof(F), "size");
static_assert(offsetof(T, version) == offsetof(F, version) && std::is_same<decltype(T::version), decltype(F::version)>::value, "version");
static_assert(offsetof(T, style) == offsetof(F, style) && std::is_same<decltype(T::style), decltype(F::style)>::value, "style");
static_assert(offsetof(T, name) == offsetof(F, name) && std::is_same<decltype(T::name), decltype(F::name)>::value, "name");
static_assert(offsetof(T, info) == offsetof(F, info) && std::is_same<decltype(T::info), decltype(F::info)>::value, "info");
static_assert(offsetof(T, author) == offsetof(F, author) && std::is_same<decltype(T::author), decltype(F::author)>::value, "author");
static_assert(offsetof(T, handle) == offsetof(F, handle) && std::is_same<decltype(T::handle), decltype(F::handle)>::value, "handle");
static_assert(offsetof(T, creator) == offsetof(F, creator) && sizeof(T::creator) == sizeof(F::creator), "creator");
static_assert(std::is_same<decltype(T::creator.v1), decltype(F::creator.v1)>::value, "creator.v1");
static_assert(std::is_same<decltype(T::creator.v2), decltype(F::creator.v2)>::value, "creator.v2");
static_assert(std::is_same<tree::lammpsplugin_regfunc, void (*)(T *, void *)>::value, "regfunc tree");
static_assert(std::is_same<fam::lammpsplugin_regfunc, void (*)(F *, void *)>::value, "regfunc fam");
EOF
g++ -std=c++17 -fsyntax-only "$check_dir/check.cpp" 2>"$check_dir/check.log" \
  || { cat "$check_dir/check.log" >&2; die "src/USER-FAM/fam_lammpsplugin.h does not match $TREE/src/lammpsplugin.h"; }

# ---------------------------------------------------------------- 3. the environment (venv)
REQ="$ROOT/tools/requirements.txt"
if [ ! -x "$ENVDIR/bin/python" ]; then
  log "creating $ENVDIR"
  python3 -m venv "$ENVDIR"
fi
PY="$ENVDIR/bin/python"
py_stamp="$ENVDIR/.fam-python.sha"
py_want="$(hash_of "$REQ" "$ROOT/python/pyproject.toml" - <<<"$(mpicc -showme:version)")"
if ! stamp_ok "$py_stamp" "$py_want"; then
  log "installing Python packages (mpi4py from source against Open MPI)"
  "$PY" -m pip install -q --upgrade pip setuptools wheel >/dev/null
  # the pinned set of the main route, minus the wheel's LAMMPS and MPICH
  grep -vE '^\s*(#|$)' "$REQ" | grep -viE '^(lammps|mpich|mpi4py)\b' > "$ENVDIR/.fam-req.txt"
  "$PY" -m pip install -q -r "$ENVDIR/.fam-req.txt"
  MPICC=mpicc "$PY" -m pip install -q --no-cache-dir --no-binary mpi4py --force-reinstall --no-deps mpi4py
  "$PY" - <<'PY' || die "mpi4py is not built against Open MPI"
from mpi4py import MPI
v = MPI.Get_library_version()
assert "Open MPI" in v, v
PY
  echo "$py_want" > "$py_stamp"
fi
fam_stamp="$ENVDIR/.fam-package"
fam_want="$ROOT $(hash_of "$ROOT/python/pyproject.toml")"
if ! stamp_ok "$fam_stamp" "$fam_want"; then
  log "installing the fam package (editable) from $ROOT/python"
  "$PY" -m pip install -q --no-deps -e "$ROOT/python" >"$CACHE/fam-install.log" 2>&1 \
    || { cat "$CACHE/fam-install.log" >&2; die "pip install -e $ROOT/python failed"; }
  echo "$fam_want" > "$fam_stamp"
fi

# ---------------------------------------------------------------- 4. LAMMPS (cached)
PKGS="MOLECULE PLUGIN MC ${FAM_LAMMPS_PACKAGES:-}"
CMAKE_ARGS=(
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$ENVDIR" -DCMAKE_INSTALL_LIBDIR=lib
  -DBUILD_SHARED_LIBS=on -DBUILD_MPI=on -DBUILD_OMP=off -DLAMMPS_SIZES=smallbig
  -DMPI_C_COMPILER=mpicc -DMPI_CXX_COMPILER=mpicxx
  -DPython_EXECUTABLE="$PY" -DWITH_JPEG=off -DWITH_PNG=off -DWITH_FFMPEG=off
  -DBUILD_TOOLS=off -DBUILD_LAMMPS_SHELL=off -DBUILD_DOC=off -DENABLE_TESTING=off
  -DCMAKE_INSTALL_RPATH="$ENVDIR/lib"
)
for p in $PKGS; do CMAKE_ARGS+=("-DPKG_$p=on"); done
lmp_stamp="$BUILD/.fam-installed"
lmp_want="$(hash_str "$TREE ${CMAKE_ARGS[*]} $(mpicc -showme:version)")"
if ! stamp_ok "$lmp_stamp" "$lmp_want" || [ ! -x "$ENVDIR/bin/lmp" ] || [ ! -f "$ENVDIR/lib/liblammps.so" ]; then
  log "configuring LAMMPS ($(basename "$TREE"); packages: $PKGS)"
  rm -f "$lmp_stamp"
  t0=$(date +%s)
  cmake -S "$TREE/cmake" -B "$BUILD" "${CMAKE_ARGS[@]}" >"$CACHE/lammps-configure.log" 2>&1 \
    || { tail -40 "$CACHE/lammps-configure.log" >&2; die "LAMMPS cmake configure failed"; }
  log "building LAMMPS with $JOBS jobs (log: $CACHE/lammps-build.log)"
  cmake --build "$BUILD" -j "$JOBS" >"$CACHE/lammps-build.log" 2>&1 \
    || { tail -40 "$CACHE/lammps-build.log" >&2; die "LAMMPS build failed"; }
  cmake --install "$BUILD" >"$CACHE/lammps-install.log" 2>&1 \
    || { tail -40 "$CACHE/lammps-install.log" >&2; die "LAMMPS install failed"; }
  log "installing the lammps Python module into $ENVDIR"
  cmake --build "$BUILD" --target install-python >>"$CACHE/lammps-install.log" 2>&1 \
    || { tail -40 "$CACHE/lammps-install.log" >&2; die "LAMMPS install-python failed"; }
  echo "$lmp_want" > "$lmp_stamp"
  log "LAMMPS built and installed in $(( $(date +%s) - t0 )) s"
fi

# ---------------------------------------------------------------- 5. the FAM plugin
PLUGBUILD="$CACHE/plugin-$(hash_str "$ROOT" | cut -c1-12)"
plug_stamp="$ENVDIR/lib/fam-plugins/.fam-plugin.sha"  # what the installed famplugin.so is from
plug_want="$PLUGBUILD $(hash_of "$ROOT/CMakeLists.txt" "$ROOT"/src/USER-FAM/* "$lmp_stamp" - <<<"$(ls "$ROOT/src/USER-FAM")")"
if ! stamp_ok "$plug_stamp" "$plug_want" || [ ! -f "$ENVDIR/lib/fam-plugins/famplugin.so" ]; then
  log "building the FAM plugin (FAM_LAMMPS=tree) from $ROOT/src/USER-FAM"
  mkdir -p "$ENVDIR/lib/fam-plugins"
  rm -f "$plug_stamp"
  cmake -S "$ROOT" -B "$PLUGBUILD" -DFAM_LAMMPS=tree -DLAMMPS_SOURCE_DIR="$TREE/src" \
    -DLAMMPS_LIBRARY="$ENVDIR/lib/liblammps.so" -DCMAKE_BUILD_TYPE=Release \
    -DMPI_CXX_COMPILER=mpicxx >"$PLUGBUILD.configure.log" 2>&1 \
    || { tail -40 "$PLUGBUILD.configure.log" >&2; die "plugin cmake configure failed"; }
  cmake --build "$PLUGBUILD" -j "$JOBS" >"$PLUGBUILD.build.log" 2>&1 \
    || { tail -60 "$PLUGBUILD.build.log" >&2; die "plugin build failed"; }
  cp -f "$PLUGBUILD/famplugin.so" "$ENVDIR/lib/fam-plugins/famplugin.so.tmp"
  mv -f "$ENVDIR/lib/fam-plugins/famplugin.so.tmp" "$ENVDIR/lib/fam-plugins/famplugin.so"
  echo "$plug_want" > "$plug_stamp"
fi
# its time stamp says "current for these sources" (the tests refuse a plugin older than them):
# a fresh checkout of the same sources finds the cached build and only renews the stamp
touch "$ENVDIR/lib/fam-plugins/famplugin.so"

# ---------------------------------------------------------------- 6. optional: FAM built in
if [ "${FAM_BUILTIN:-0}" = 1 ]; then
  BB="$CACHE/build-builtin"
  bi_stamp="$BB/.fam-builtin.sha"
  bi_want="$(hash_of "$ROOT"/src/USER-FAM/* "$lmp_stamp")"
  if ! stamp_ok "$bi_stamp" "$bi_want" || [ ! -x "$ENVDIR/bin/lmp_fam" ]; then
    log "building lmp_fam (FAM compiled into LAMMPS) in $BB"
    # a copy of the tree whose src/ also holds the FAM sources (the style macros in the
    # headers register them); the plugin entry point is left out
    BT="$CACHE/tree-builtin"
    rm -rf "$BT"; mkdir -p "$BT"
    for d in "$TREE"/*; do [ "$(basename "$d")" = src ] || ln -s "$d" "$BT/"; done
    cp -al "$TREE/src" "$BT/src"  # hard links: cheap; FAM files are added under new names
    for f in "$ROOT"/src/USER-FAM/*.{cpp,h}; do
      case "$(basename "$f")" in fam_plugin.cpp|fam_lammpsplugin.h) ;; *) cp "$f" "$BT/src/";; esac
    done
    cmake -S "$BT/cmake" -B "$BB" "${CMAKE_ARGS[@]}" -DBUILD_SHARED_LIBS=off -DLAMMPS_MACHINE=fam \
      -DCMAKE_INSTALL_PREFIX="$BB/install" >"$BB.configure.log" 2>&1 \
      || { tail -40 "$BB.configure.log" >&2; die "builtin configure failed"; }
    cmake --build "$BB" -j "$JOBS" --target lmp >"$BB.build.log" 2>&1 \
      || { tail -60 "$BB.build.log" >&2; die "builtin build failed"; }
    cp -f "$BB/lmp_fam" "$ENVDIR/bin/lmp_fam"
    echo "$bi_want" > "$bi_stamp"
  fi
fi

# ---------------------------------------------------------------- 7. environment glue
# mpirun of this environment is Open MPI's; tests find lmp next to the lammps module
ln -sf "$(command -v mpirun)" "$ENVDIR/bin/mpirun"
ln -sf "$(command -v mpiexec)" "$ENVDIR/bin/mpiexec"
LMPMOD="$("$PY" -c 'import importlib.util,os;print(os.path.dirname(importlib.util.find_spec("lammps").origin))' 2>/dev/null)" \
  || die "the lammps Python module is not importable in $ENVDIR"
ln -sf "$ENVDIR/bin/lmp" "$LMPMOD/lmp"
marker="# >>> FAM for LAMMPS (Open MPI route) >>>"
if ! grep -qF "$marker" "$ENVDIR/bin/activate"; then
  cat >> "$ENVDIR/bin/activate" <<ACT
$marker
export LAMMPS_PLUGIN_PATH="\$VIRTUAL_ENV/lib/fam-plugins\${LAMMPS_PLUGIN_PATH:+:\$LAMMPS_PLUGIN_PATH}"
export FAM_PLUGIN_DIR="\$VIRTUAL_ENV/lib/fam-plugins"
export LD_LIBRARY_PATH="\$VIRTUAL_ENV/lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}"
# <<< FAM for LAMMPS (Open MPI route) <<<
ACT
fi
# smoke test: the tree's lmp loads the plugin from LAMMPS_PLUGIN_PATH alone
out="$(cd "$CACHE" && echo 'plugin list' | LAMMPS_PLUGIN_PATH="$ENVDIR/lib/fam-plugins" \
       LD_LIBRARY_PATH="$ENVDIR/lib" "$ENVDIR/bin/lmp" -nocite -log none 2>&1)" \
  || { echo "$out" >&2; die "lmp does not start"; }
for s in "bond style plugin fam" "angle style plugin fam" "dihedral style plugin fam" \
         "improper style plugin fam" "fix style plugin fam/topology" "fix style plugin fam/damping"; do
  echo "$out" | grep -q "$s" || log "warning: the tree's lmp does not list '$s' (plugin incomplete?)"
done
log "ready in $(( $(date +%s) - t_start )) s: . $ENVDIR/bin/activate"
exit 0
}
