#!/usr/bin/env bash
# Builds a small, self-contained, CUDA-aware Open MPI from the Debian bookworm source
# package, so the CUDA-aware MPI path of hydrosph can be tested on a GPU machine whose
# own Open MPI was built without CUDA support.
#
# Usage: tools/build-cuda-aware-openmpi.sh [PREFIX]        (default PREFIX: /tmp/ompi-cuda)
#
# The result is meant to be carried to the GPU machine inside the working tree (64 MiB
# limit in all), so it is trimmed hard: C/C++ MPI and mpirun only, no Fortran, no
# OpenSHMEM, no ROMIO (MPI-IO still works through OMPIO), no docs, no static libs,
# everything stripped. It must load on a machine that lacks this machine's -dev
# packages, so hwloc, libevent and PMIx are Open MPI's embedded copies and every
# optional network/batch library (UCX, verbs, libfabric, PSM, Slurm PMI, ...) is off.
# CUDA: Open MPI 4.1 needs only cuda.h at build time; libcuda.so (the driver) is
# dlopen()ed at run time, so this builds on a machine with the toolkit but no GPU.
# Install it at the same PREFIX on the GPU machine (the paths are baked into the
# wrappers and the rpath); OPAL_PREFIX=<dir> + LD_LIBRARY_PATH=<dir>/lib also work
# from another directory (checked below).
# Note: in Open MPI 4.1, MPIX_Query_cuda_support() returns the build-time constant
# (OPAL_CUDA_SUPPORT, 1 here) even when libcuda.so.1 cannot be loaded; mpirun then only
# warns ("CUDA-aware support is disabled"). It is not a run-time probe of the driver.
#
# Idempotent: a stamp (hash of source tarball + configure line + this script's patch
# level) in PREFIX says what was built; when it matches, only the checks are run.
# Environment knobs: CUDA_HOME (/usr/local/cuda), OMPI_SRC_DIR (/tmp/ompisrc, where the
# Debian source is/gets downloaded), OMPI_WORK_DIR (/tmp/ompi-cuda-work, build tree),
# JOBS (2). The build runs under `nice -n 19`: the machine is shared.
set -euo pipefail

PREFIX=${1:-/tmp/ompi-cuda}
CUDA_HOME=${CUDA_HOME:-/usr/local/cuda}
SRC_DIR=${OMPI_SRC_DIR:-/tmp/ompisrc}
WORK=${OMPI_WORK_DIR:-/tmp/ompi-cuda-work}
JOBS=${JOBS:-2}
MARKER=.hydrosph-cuda-ompi-stamp   # lives in PREFIX; also marks the prefix as ours
PATCH_LEVEL=3                      # bump when the source patching below changes

log() { echo "build-cuda-aware-openmpi: $*" >&2; }
die() { log "error: $*"; exit 1; }

case "$PREFIX" in /*) ;; *) die "PREFIX must be an absolute path (got '$PREFIX')";; esac
[[ -f "$CUDA_HOME/include/cuda.h" ]] || die "no $CUDA_HOME/include/cuda.h (set CUDA_HOME)"

# --- 1. Debian source package ------------------------------------------------------
# The orig tarball is upstream's release tarball; it still has the embedded hwloc 2.0.x,
# libevent 2.0.22 and PMIx 3.x that we build against. Debian's patches only concern
# packaging (libdir layout, pkg-config names, Fortran, man pages, other arches), so the
# pristine upstream tree is used.
find_tarball() { ls "$SRC_DIR"/openmpi_*.orig.tar.* 2>/dev/null | sort -V | tail -n1 || true; }
TARBALL=$(find_tarball)
if [[ -z "$TARBALL" ]]; then
  [[ $(id -u) -eq 0 ]] || die "Debian source not in $SRC_DIR and not root: run as root or fetch it with 'apt-get source --download-only openmpi' in $SRC_DIR"
  if ! grep -rqsE '^(deb-src|Types:.*deb-src)' /etc/apt/sources.list /etc/apt/sources.list.d/; then
    # bookworm images ship deb822 sources without deb-src; add one for the same mirror.
    log "adding a deb-src entry (/etc/apt/sources.list.d/debsrc.sources)"
    cat >/etc/apt/sources.list.d/debsrc.sources <<'EOF'
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: bookworm
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  fi
  apt-get update -qq
  mkdir -p "$SRC_DIR"
  (cd "$SRC_DIR" && apt-get source --download-only openmpi)
  TARBALL=$(find_tarball)
  [[ -n "$TARBALL" ]] || die "apt-get source did not produce openmpi_*.orig.tar.* in $SRC_DIR"
fi
log "source: $TARBALL"

# --- 2. configure line --------------------------------------------------------------
CONFIGURE_ARGS=(
  --prefix="$PREFIX"
  --with-cuda="$CUDA_HOME"
  # embedded copies, so nothing from this machine's libhwloc/libevent/libpmix is needed
  --with-hwloc=internal --with-libevent=internal --with-pmix=internal
  # hwloc PCI discovery would pull in libpciaccess; zlib is only PMIx message compression;
  # libltdl is not needed (the dl framework uses dlopen() directly, which CUDA needs)
  --disable-hwloc-pci --without-zlib --without-libltdl
  # only what C/C++ MPI programs and mpirun need
  --disable-mpi-fortran --disable-oshmem --disable-mpi-java --disable-io-romio
  --enable-shared --disable-static
  # no optional transports / launchers / file systems that link external libraries
  --without-ucx --without-verbs --without-ofi --without-psm --without-psm2 --without-mxm
  --without-fca --without-hcoll --without-ucc --without-knem --without-xpmem
  --without-portals4 --without-ugni --without-usnic --without-libnl
  --without-pmi --without-tm --without-lsf --without-alps --without-singularity
  --without-lustre --without-gpfs --without-ime --without-pvfs2
  --without-memkind --without-valgrind --without-x
  # The embedded libevent would call glibc's arc4random (new in glibc 2.36) and so need
  # glibc >= 2.36 at run time; its own fallback (/dev/urandom) keeps the floor at 2.34.
  ac_cv_func_arc4random=no ac_cv_func_arc4random_buf=no
)
STAMP=$( { sha256sum "$TARBALL" | cut -d' ' -f1; printf '%s\n' "${CONFIGURE_ARGS[@]}" "patch=$PATCH_LEVEL"; } | sha256sum | cut -d' ' -f1)

# --- 3. build + install (skipped when PREFIX already holds this exact build) ------------
if [[ -f "$PREFIX/$MARKER" && $(cat "$PREFIX/$MARKER") == "$STAMP" ]]; then
  log "$PREFIX already holds this build (stamp matches); only re-running the checks"
else
  # Never wipe a directory we did not create: PREFIX must be absent, empty, or ours.
  if [[ -d "$PREFIX" && -n $(ls -A "$PREFIX") ]]; then
    [[ -f "$PREFIX/$MARKER" ]] || die "$PREFIX exists, is not empty and was not made by this script; refusing to overwrite"
    log "removing previous build in $PREFIX"
    rm -rf "$PREFIX"
  fi

  if [[ ! -f "$WORK/.stamp" || $(cat "$WORK/.stamp") != "$STAMP" ]]; then
    rm -rf "$WORK"
    mkdir -p "$WORK/build"
    tar -C "$WORK" --no-same-owner -xf "$TARBALL"
    # (top-level directory found after extracting: `tar -t | head` would die of SIGPIPE
    # under pipefail)
    SRC=$(find "$WORK" -mindepth 1 -maxdepth 1 -type d -name 'openmpi-*' | head -n1)
    [[ -n "$SRC" ]] || die "no openmpi-* directory in $TARBALL"
    # The tarball must still carry the embedded copies (Debian did not strip them in
    # 4.1.4; fail loudly if a later source package does).
    for d in opal/mca/hwloc/hwloc201/hwloc opal/mca/event/libevent2022/libevent opal/mca/pmix/pmix3x/pmix; do
      [[ -f "$SRC/$d/Makefile.in" ]] || die "embedded $d missing from $TARBALL"
    done
    # Patch (the only one): with arc4random disabled above, the embedded libevent 2.0.22
    # compiles its own static arc4random_buf(), which clashes with the declaration that
    # glibc >= 2.36 puts in <stdlib.h> ("static declaration follows non-static"). Rename
    # libevent's private copies before evutil_rand.c includes arc4random.c.
    rand_c="$SRC/opal/mca/event/libevent2022/libevent/evutil_rand.c"
    grep -q 'ev_compat_arc4random' "$rand_c" || sed -i \
      '/^#define ARC4RANDOM_NOUNIFORM$/a #define arc4random ev_compat_arc4random\n#define arc4random_buf ev_compat_arc4random_buf\n#define arc4random_uniform ev_compat_arc4random_uniform\n#define arc4random_stir ev_compat_arc4random_stir\n#define arc4random_addrandom ev_compat_arc4random_addrandom' \
      "$rand_c"
    grep -q '^#define arc4random_buf ev_compat_arc4random_buf$' "$rand_c" || die "patching $rand_c failed"
    # No source patches are needed for CUDA 13: the only file that includes cuda.h
    # (opal/mca/common/cuda/common_cuda.c) declares its own function-pointer types and
    # looks the driver entry points up by name with dlsym; cuda.h's _v2 renames
    # (cuMemAlloc -> cuMemAlloc_v2, ...) still exist in driver 580's libcuda.
    log "configuring in $WORK/build"
    (cd "$WORK/build" && nice -n 19 "$SRC/configure" "${CONFIGURE_ARGS[@]}" >configure.log 2>&1) \
      || { tail -n 40 "$WORK/build/configure.log" >&2; die "configure failed (see $WORK/build/configure.log)"; }
    echo "$STAMP" >"$WORK/.stamp"
  fi
  # configure's summary must show CUDA; otherwise it silently builds a non-CUDA MPI.
  grep -qE '^CUDA support: yes' "$WORK/build/configure.log" \
    || die "configure did not enable CUDA support (see $WORK/build/configure.log)"

  log "building (make -j$JOBS under nice; log: $WORK/build/make.log)"
  (cd "$WORK/build" && nice -n 19 make -j"$JOBS" >make.log 2>&1) \
    || { tail -n 40 "$WORK/build/make.log" >&2; die "make failed (see $WORK/build/make.log)"; }
  (cd "$WORK/build" && nice -n 19 make install >install.log 2>&1) \
    || { tail -n 40 "$WORK/build/install.log" >&2; die "make install failed"; }

  # --- 4. trim: docs, libtool archives, Fortran leftovers, debug info -------------------
  rm -rf "$PREFIX/share/man" "$PREFIX/share/doc"
  find "$PREFIX" \( -name '*.la' -o -name '*.a' \) -type f -delete
  # --disable-mpi-fortran still installs the Fortran wrapper names; drop them so nobody
  # mistakes this build for one with Fortran.
  rm -f "$PREFIX"/bin/mpif77 "$PREFIX"/bin/mpif90 "$PREFIX"/bin/mpifort \
        "$PREFIX"/share/openmpi/mpif77-wrapper-data.txt "$PREFIX"/share/openmpi/mpif90-wrapper-data.txt \
        "$PREFIX"/share/openmpi/mpifort-wrapper-data.txt "$PREFIX"/lib/pkgconfig/ompi-fort.pc
  # Strip every ELF file (libraries: only unneeded symbols, so they stay linkable).
  while IFS= read -r -d '' f; do
    [[ $(head -c4 "$f" | od -An -c | tr -d ' ') == '177ELF' ]] || continue
    case "$f" in
      *.so|*.so.*) strip --strip-unneeded "$f" ;;
      *) strip "$f" ;;
    esac
  done < <(find "$PREFIX" -type f -print0)
  echo "$STAMP" >"$PREFIX/$MARKER"
fi

# --- 5. checks -----------------------------------------------------------------------
# (a) the library was built with CUDA support (the MCA parameter is named
#     mpi_built_with_cuda_support in 4.1; opal_built_with_cuda_support in newer releases)
cuda_line=$("$PREFIX/bin/ompi_info" --parsable --all | grep -E '(opal|mpi)_built_with_cuda_support:value' || true)
log "ompi_info: $(tr '\n' ' ' <<<"${cuda_line:-<no *_built_with_cuda_support parameter>}")"
grep -q 'opal_built_with_cuda_support:value:true' <<<"$cuda_line" && ! grep -q ':value:false' <<<"$cuda_line" \
  || die "ompi_info does not report CUDA support"
# (b) mpi-ext.h, as seen by a program compiled with this mpicc, defines
#     MPIX_CUDA_AWARE_SUPPORT to 1 (hydrosph's compile-time switch)
printf '%s\n' '#include <mpi.h>' '#include <mpi-ext.h>' \
  '#if !defined(MPIX_CUDA_AWARE_SUPPORT) || MPIX_CUDA_AWARE_SUPPORT != 1' \
  '#error "MPIX_CUDA_AWARE_SUPPORT is not 1"' '#endif' \
  | "$PREFIX/bin/mpicc" -E -x c - -o /dev/null \
  || die "mpi-ext.h does not define MPIX_CUDA_AWARE_SUPPORT 1"
log "mpi-ext.h: MPIX_CUDA_AWARE_SUPPORT 1"
# (c) relocation fallback: a copy elsewhere works with OPAL_PREFIX (+ LD_LIBRARY_PATH,
#     since the rpath points at PREFIX) -- it must find its own components, not PREFIX's.
reloc=$(mktemp -d)
trap 'rm -rf "$reloc"' EXIT
cp -a "$PREFIX" "$reloc/ompi"
reloc_line=$(OPAL_PREFIX="$reloc/ompi" LD_LIBRARY_PATH="$reloc/ompi/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" \
  "$reloc/ompi/bin/ompi_info" --parsable --all | grep -E '(opal|mpi)_built_with_cuda_support:value|mca:opal:base:param:opal_prefix:value|mca_component_path:value' || true)
grep -q ":value:true" <<<"$reloc_line" && grep -q "$reloc/ompi" <<<"$reloc_line" \
  || die "relocated copy (OPAL_PREFIX=$reloc/ompi) did not work: $reloc_line"
log "OPAL_PREFIX relocation: ok"
# (d) what it needs from the target machine: only glibc (no libstdc++, no -dev packages)
glibc_max=$(find "$PREFIX" -type f \( -name '*.so*' -o -perm -u+x \) -exec objdump -T {} + 2>/dev/null \
  | grep -oE 'GLIBC_[0-9.]+' | sort -uV | tail -n1 || true)
log "needs glibc >= ${glibc_max#GLIBC_}"

log "installed size: $(du -sh "$PREFIX" | cut -f1) in $PREFIX"
