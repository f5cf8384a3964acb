#!/usr/bin/env bash
# Set up everything rollerdem needs on Debian 12 and build it.
#
#   bash scripts/setup.sh            # packages, Kokkos (OpenMP+Serial), build/
#   bash scripts/setup.sh --cuda     # same, plus a CUDA Kokkos and a compile-only build-cuda/
#
# Runs as root on a fresh Debian 12 (debootstrap minbase is enough); idempotent, and a rerun
# only re-runs the project's own incremental build.
#
# Environment (all optional):
#   ROLLERDEM_KOKKOS_ROOT or Kokkos_ROOT   use this Kokkos install instead of building one; it must
#                                          have OpenMP, CUDA or HIP enabled
#   ROLLERDEM_KOKKOS_CUDA_ROOT             use this CUDA Kokkos install for the --cuda build
#   ROLLERDEM_CMAKE_ARGS                   extra arguments for configuring build/ (split on blanks)
#   ROLLERDEM_CUDA_CMAKE_ARGS              extra arguments for configuring build-cuda/
#   ROLLERDEM_SETUP_DEPS_ONLY=1            stop after the dependencies; build nothing of the project
#   ROLLERDEM_DEPS_DIR                     where Kokkos is built and kept (default: <repo>/.deps)
#   ROLLERDEM_NVCC                         nvcc for --cuda (default: nvcc on PATH, else
#                                          /usr/local/cuda/bin/nvcc); "none" skips the CUDA check
#   ROLLERDEM_CUDA_TARGETS                 targets the --cuda check compiles (default "rollerdem
#                                          rollerdem_bench rollerdem_floor": kernels, core, program,
#                                          benchmark, the peer run's floor kernel; the
#                                          tests hold no device code; "rollerdem_tests" is the whole tree)
#   ROLLERDEM_JOBS                         parallel build jobs (default 2)
#   ROLLERDEM_SETUP_REPORT                 file to which one "phase<TAB>seconds<TAB>status" line per
#                                          phase is appended (scripts/test.sh reads it)
set -euo pipefail

usage() {
    sed -n '2,/^set -euo/p' "${BASH_SOURCE[0]}" | sed -e '$d' -e 's/^# \{0,1\}//'
}

WANT_CUDA=0
for arg in "$@"; do
    case "$arg" in
        --cuda) WANT_CUDA=1 ;;
        -h | --help) usage; exit 0 ;;
        *) echo "setup.sh: unknown argument '$arg' (try --help)" >&2; exit 2 ;;
    esac
done

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

DEPS="${ROLLERDEM_DEPS_DIR:-$ROOT/.deps}"
mkdir -p "$DEPS"
DEPS="$(cd "$DEPS" && pwd)"
JOBS="${ROLLERDEM_JOBS:-2}"
DEPS_ONLY="${ROLLERDEM_SETUP_DEPS_ONLY:-0}"
REPORT="${ROLLERDEM_SETUP_REPORT:-}"

KOKKOS_VERSION="3.4.01"           # the Kokkos inside Debian 12's trilinos 13.2 source package
DEBSRC_FILE=/etc/apt/sources.list.d/rollerdem-deb-src.sources
# Bump a recipe number to force a rebuild of that Kokkos variant.
OPENMP_RECIPE="kokkos-${KOKKOS_VERSION} openmp+serial release c++17 pic recipe=1"
CUDA_RECIPE="kokkos-${KOKKOS_VERSION} cuda+serial ampere80+sm_90 lambda release c++17 cuda13-patches recipe=2"
STAMP_NAME=.rollerdem-kokkos-stamp

log() { printf '\n==> %s\n' "$*"; }
note() { printf '    %s\n' "$*"; }
die() { printf '\nsetup.sh: ERROR: %s\n' "$*" >&2; exit 1; }

# ---------------------------------------------------------------- phase timing
PHASE_SUMMARY=()
CUR_PHASE=""
CUR_T0=0
phase_begin() { CUR_PHASE="$1"; CUR_T0=$(date +%s); log "phase: $1"; }
phase_end() {   # $1: ok | cached | given | "skipped: <why>"
    local secs=$(($(date +%s) - CUR_T0)) label="$1"
    local shown="$CUR_PHASE ${secs} s"
    [[ "$label" == ok ]] || shown+=" ($label)"
    PHASE_SUMMARY+=("$shown")
    [[ -z "$REPORT" ]] || printf '%s\t%s\t%s\n' "$CUR_PHASE" "$secs" "$label" >>"$REPORT"
    CUR_PHASE=""
}
# shellcheck disable=SC2317  # called through the EXIT trap
on_exit() {
    local rc=$?
    if [[ -n "$CUR_PHASE" ]]; then          # a phase was interrupted by an error
        local secs=$(($(date +%s) - CUR_T0))
        PHASE_SUMMARY+=("$CUR_PHASE ${secs} s (FAILED)")
        [[ -z "$REPORT" ]] || printf '%s\t%s\t%s\n' "$CUR_PHASE" "$secs" failed >>"$REPORT"
    fi
    if ((${#PHASE_SUMMARY[@]})); then
        local joined="" item
        for item in "${PHASE_SUMMARY[@]}"; do joined+="${joined:+, }$item"; done
        echo
        echo "setup phase times: $joined"
    fi
    ((rc == 0)) || echo "setup.sh: FAILED (exit $rc)" >&2
}
trap on_exit EXIT

as_root() {
    if ((EUID == 0)); then "$@"
    elif command -v sudo >/dev/null 2>&1; then sudo "$@"
    else die "need root for: $*"
    fi
}

APT_UPDATED=0
apt_update() {
    ((APT_UPDATED)) && return 0
    as_root apt-get update
    APT_UPDATED=1
}

# ---------------------------------------------------------------- 1. Debian packages
PACKAGES=(
    build-essential cmake pkg-config ca-certificates dpkg-dev tar gzip xz-utils
    libeigen3-dev libhdf5-dev catch2 libtoml11-dev libcli11-dev libfmt-dev
    python3 python3-h5py python3-matplotlib python3-numpy
    python3-dev pybind11-dev python3-pytest
    openmpi-bin libopenmpi-dev
)

install_packages() {
    phase_begin packages
    local missing=() p status
    for p in "${PACKAGES[@]}"; do
        status="$(dpkg-query -W -f='${db:Status-Abbrev}' "$p" 2>/dev/null || true)"
        [[ "$status" == ii* ]] || missing+=("$p")
    done
    if ((${#missing[@]} == 0)); then
        note "all ${#PACKAGES[@]} Debian packages present"
        phase_end cached
        return
    fi
    note "installing: ${missing[*]}"
    apt_update
    as_root env DEBIAN_FRONTEND=noninteractive \
        apt-get install -y --no-install-recommends "${missing[@]}"
    phase_end ok
}

# ---------------------------------------------------------------- Kokkos helpers
# Path of KokkosCore_config.h below an install prefix, or nothing.
kokkos_config_header() {
    find -H "$1" -maxdepth 4 -name KokkosCore_config.h -print -quit 2>/dev/null || true
}

# Succeeds when the install at $1 has one of the listed backends (regex alternatives) enabled.
kokkos_has_backend() {
    local hdr
    hdr="$(kokkos_config_header "$1")"
    [[ -n "$hdr" ]] || return 1
    grep -Eq "^[[:space:]]*#[[:space:]]*define[[:space:]]+KOKKOS_ENABLE_($2)([[:space:]]|\$)" "$hdr"
}

stamp_ok() {   # $1 prefix, $2 recipe
    [[ -f "$1/$STAMP_NAME" ]] && [[ "$(cat "$1/$STAMP_NAME")" == "$2" ]]
}

# Finds the trilinos source tarball in $DEPS/src, downloading it first if needed.
TRILINOS_TARBALL=""
find_trilinos_tarball() {
    local f
    for f in "$DEPS"/src/trilinos_*.orig.tar.*; do
        [[ -f "$f" ]] && { TRILINOS_TARBALL="$f"; return 0; }
    done
    return 1
}

have_deb_src() {
    local f
    for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
        [[ -f "$f" ]] && grep -Eq '^[[:space:]]*deb-src[[:space:]]' "$f" && return 0
    done
    for f in /etc/apt/sources.list.d/*.sources; do
        [[ -f "$f" ]] && grep -Eiq '^[[:space:]]*Types:.*deb-src' "$f" && return 0
    done
    return 1
}

fetch_trilinos_source() {
    find_trilinos_tarball && return 0
    if ! have_deb_src; then
        note "no deb-src entry in apt's sources: adding $DEBSRC_FILE"
        local keyring=/usr/share/keyrings/debian-archive-keyring.gpg
        {
            echo "# Added by rollerdem's scripts/setup.sh: source packages (Kokkos from trilinos)."
            echo "Types: deb-src"
            echo "URIs: http://deb.debian.org/debian"
            echo "Suites: bookworm"
            echo "Components: main"
            [[ -f "$keyring" ]] && echo "Signed-By: $keyring"
        } | as_root tee "$DEBSRC_FILE" >/dev/null
        APT_UPDATED=0
    fi
    apt_update
    local dl="$DEPS/src/download.tmp"
    rm -rf "$dl"
    mkdir -p "$dl"
    note "downloading Debian's trilinos source package (about 170 MB) into $DEPS/src"
    (cd "$dl" && apt-get source --download-only trilinos)
    mv "$dl"/* "$DEPS/src/"
    rmdir "$dl"
    find_trilinos_tarball || die "apt-get source trilinos gave no trilinos_*.orig.tar.* in $DEPS/src"
}

# Extracts the stand-alone Kokkos tree (packages/kokkos) of the trilinos tarball into $1.
extract_kokkos_tree() {
    local dest="$1"
    [[ -f "$dest/.rollerdem-extracted" ]] && return 0
    fetch_trilinos_source
    note "extracting packages/kokkos from $(basename "$TRILINOS_TARBALL")"
    local tmp="$dest.tmp"
    rm -rf "$dest" "$tmp"
    mkdir -p "$tmp"
    tar -xf "$TRILINOS_TARBALL" -C "$tmp" --wildcards '*/packages/kokkos/*'
    local tree
    tree="$(find "$tmp" -mindepth 3 -maxdepth 3 -type d -path '*/packages/kokkos' -print -quit)"
    [[ -n "$tree" && -f "$tree/CMakeLists.txt" ]] || die "no packages/kokkos/CMakeLists.txt in $TRILINOS_TARBALL"
    local major minor patch
    major="$(sed -n 's/^ *set(Kokkos_VERSION_MAJOR \([0-9]*\)).*/\1/p' "$tree/CMakeLists.txt" | head -1)"
    minor="$(sed -n 's/^ *set(Kokkos_VERSION_MINOR \([0-9]*\)).*/\1/p' "$tree/CMakeLists.txt" | head -1)"
    patch="$(sed -n 's/^ *set(Kokkos_VERSION_PATCH \([0-9]*\)).*/\1/p' "$tree/CMakeLists.txt" | head -1)"
    local found
    found="$(printf '%s.%s.%02d' "$major" "$minor" "$((10#${patch:-0}))")"
    [[ "$found" == "$KOKKOS_VERSION" ]] ||
        die "trilinos source has Kokkos '$found', this script is written for $KOKKOS_VERSION (Debian 12's trilinos 13.2)"
    mv "$tree" "$dest"
    rm -rf "$tmp"
    touch "$dest/.rollerdem-extracted"
}

# ---------------------------------------------------------------- 2. Kokkos (OpenMP + Serial)
KOKKOS_ROOT_USED=""
setup_kokkos() {
    phase_begin kokkos
    local user_root="${ROLLERDEM_KOKKOS_ROOT:-${Kokkos_ROOT:-}}"
    if [[ -n "$user_root" ]]; then
        [[ -d "$user_root" ]] || die "Kokkos_ROOT='$user_root' is not a directory"
        user_root="$(cd "$user_root" && pwd)"
        local hdr
        hdr="$(kokkos_config_header "$user_root")"
        [[ -n "$hdr" ]] || die "Kokkos_ROOT='$user_root' holds no KokkosCore_config.h: not a Kokkos install"
        if ! kokkos_has_backend "$user_root" 'OPENMP|CUDA|HIP'; then
            die "the Kokkos at Kokkos_ROOT='$user_root' has no parallel backend: $hdr defines none of
    KOKKOS_ENABLE_OPENMP, KOKKOS_ENABLE_CUDA, KOKKOS_ENABLE_HIP (a Serial-only Kokkos, such as Debian 12's
    libtrilinos-kokkos-dev, would run rollerdem on one core). Unset Kokkos_ROOT and ROLLERDEM_KOKKOS_ROOT to
    let this script build an OpenMP Kokkos in $DEPS/kokkos-openmp."
        fi
        note "using the Kokkos at $user_root ($hdr)"
        if kokkos_has_backend "$user_root" 'CUDA'; then
            note "it has CUDA enabled: pass -DCMAKE_CXX_COMPILER=$user_root/bin/nvcc_wrapper in ROLLERDEM_CMAKE_ARGS"
        fi
        KOKKOS_ROOT_USED="$user_root"
        phase_end "given"
        return
    fi

    local prefix="$DEPS/kokkos-openmp"
    KOKKOS_ROOT_USED="$prefix"
    if stamp_ok "$prefix" "$OPENMP_RECIPE"; then
        note "Kokkos $KOKKOS_VERSION (OpenMP+Serial) already installed in $prefix"
        phase_end cached
        return
    fi

    local src="$DEPS/src/kokkos-$KOKKOS_VERSION"
    local bld="$DEPS/build/kokkos-openmp"
    extract_kokkos_tree "$src"
    rm -rf "$prefix" "$bld"
    local t0
    t0=$(date +%s)
    note "configuring Kokkos $KOKKOS_VERSION (OpenMP+Serial, Release, C++17, PIC)"
    cmake -S "$src" -B "$bld" \
        -DCMAKE_BUILD_TYPE=Release \
        -DCMAKE_INSTALL_PREFIX="$prefix" \
        -DCMAKE_CXX_COMPILER="${CXX:-g++}" \
        -DCMAKE_CXX_STANDARD=17 \
        -DCMAKE_POSITION_INDEPENDENT_CODE=ON \
        -DKokkos_ENABLE_OPENMP=ON \
        -DKokkos_ENABLE_SERIAL=ON \
        -DKokkos_ENABLE_TESTS=OFF \
        -DKokkos_ENABLE_EXAMPLES=OFF
    note "building and installing Kokkos into $prefix"
    cmake --build "$bld" -j "$JOBS" --target install
    kokkos_has_backend "$prefix" OPENMP || die "the Kokkos installed in $prefix has no KOKKOS_ENABLE_OPENMP"
    printf '%s' "$OPENMP_RECIPE" >"$prefix/$STAMP_NAME"
    note "Kokkos (OpenMP) configured, built and installed in $(($(date +%s) - t0)) s"
    rm -rf "$bld"
    phase_end ok
}

# ---------------------------------------------------------------- 3. Kokkos (CUDA), compile check only
NVCC=""
find_nvcc() {
    if [[ -n "${ROLLERDEM_NVCC:-}" ]]; then
        [[ "$ROLLERDEM_NVCC" != none ]] || return 1
        [[ -x "$ROLLERDEM_NVCC" ]] || die "ROLLERDEM_NVCC='$ROLLERDEM_NVCC' is not an executable"
        NVCC="$ROLLERDEM_NVCC"
    elif command -v nvcc >/dev/null 2>&1; then NVCC="$(command -v nvcc)"
    elif [[ -x /usr/local/cuda/bin/nvcc ]]; then NVCC=/usr/local/cuda/bin/nvcc
    else return 1
    fi
}

# The changes that make Kokkos 3.4.01 build with CUDA 13 (see shared notes) and run on Hopper; each idempotent.
patch_kokkos_for_cuda13() {
    local tree="$1"
    # (1) nvcc_wrapper's default arch: CUDA 13 refuses sm_35, and CMake's compiler check runs before
    #     Kokkos adds its own -arch.
    local wrapper="$tree/bin/nvcc_wrapper"
    sed -i -E 's/^([[:space:]]*default_arch=)"sm_[0-9]+"/\1"sm_90"/' "$wrapper"
    grep -Eq '^[[:space:]]*default_arch="sm_90"' "$wrapper" || die "could not set default_arch in $wrapper"
    # (2) -DKOKKOS_IMPL_HALF_TYPE_DEFINED goes into CMAKE_CXX_FLAGS at configure time (no file change).
    # (4, not for CUDA 13 but for Hopper) Kokkos 3.4 knows no HOPPER90: AMPERE80 emits sm_80 SASS and compute_80
    #     PTX, which an H100/H200 would JIT-compile for minutes at start. One -gencode (nvcc_wrapper accepts one
    #     arch flag) adds sm_90 SASS to every kernel of Kokkos and of every program built on it.
    local arch="$tree/cmake/kokkos_arch.cmake"
    grep -q 'rollerdem: sm_90' "$arch" || sed -i \
        's|GLOBAL_APPEND(\(KOKKOS_[A-Z]*_OPTIONS\) "${CUDA_ARCH_FLAG}=${FLAG}")|IF(FLAG STREQUAL "sm_80" AND CUDA_ARCH_FLAG STREQUAL "-arch")  # rollerdem: sm_90\n        GLOBAL_APPEND(\1 "-gencode=arch=compute_80,code=[sm_80,sm_90,compute_80]")\n      ELSE()\n        GLOBAL_APPEND(\1 "${CUDA_ARCH_FLAG}=${FLAG}")\n      ENDIF()|' \
        "$arch"
    grep -q 'code=\[sm_80,sm_90,compute_80\]' "$arch" || die "could not add sm_90 code to $arch"
    # (3) cudaMemPrefetchAsync takes a cudaMemLocation and a flags argument since CUDA 13.
    local space="$tree/core/src/Cuda/Kokkos_CudaSpace.cpp"
    python3 - "$space" <<'PY'
import sys
path = sys.argv[1]
src = open(path).read()
marker = "rollerdem: CUDA 13 cudaMemPrefetchAsync"
if marker in src:
    sys.exit(0)
name = "cudaMemPrefetchAsync("
if src.count(name) != 1:
    sys.exit("expected one %s call in %s, found %d" % (name, path, src.count(name)))
call = src.index(name)
# the call's arguments: split at top-level commas up to the matching parenthesis
depth, args, cur, i = 0, [], "", call + len(name)
while True:
    c = src[i]
    if c == "(":
        depth += 1
    elif c == ")":
        if depth == 0:
            break
        depth -= 1
    if c == "," and depth == 0:
        args.append(cur.strip()); cur = ""
    else:
        cur += c
    i += 1
args.append(cur.strip())
if len(args) != 4:
    sys.exit("unexpected cudaMemPrefetchAsync arguments in %s: %r" % (path, args))
ptr, nbytes, device, stream = (" ".join(a.split()) for a in args)
# the whole statement: from the start of its line to the end of the line holding its ';'
line_start = src.rindex("\n", 0, call) + 1
stmt_end = src.index("\n", src.index(";", i)) + 1
stmt = src[line_start:stmt_end]
indent = stmt[: len(stmt) - len(stmt.lstrip())]
head = src[line_start:call].strip()          # e.g. "CUDA_SAFE_CALL("
tail = src[i + 1 : src.index(";", i)].strip()  # e.g. ")"
new = (
    "#if CUDART_VERSION >= 13000  // " + marker + "\n"
    + indent + "{\n"
    + indent + "  cudaMemLocation loc{};\n"
    + indent + "  loc.type = cudaMemLocationTypeDevice;\n"
    + indent + "  loc.id = " + device + ";\n"
    + indent + "  " + head + "cudaMemPrefetchAsync(" + ptr + ", " + nbytes + ", loc, 0, " + stream + ")" + tail + ";\n"
    + indent + "}\n"
    + "#else\n" + stmt + "#endif\n"
)
open(path, "w").write(src[:line_start] + new + src[stmt_end:])
print("    patched cudaMemPrefetchAsync in " + path)
PY
}

KOKKOS_CUDA_ROOT_USED=""
setup_kokkos_cuda() {
    phase_begin kokkos-cuda
    if [[ -n "${ROLLERDEM_KOKKOS_CUDA_ROOT:-}" ]]; then
        local r="${ROLLERDEM_KOKKOS_CUDA_ROOT}"
        kokkos_has_backend "$r" CUDA || die "ROLLERDEM_KOKKOS_CUDA_ROOT='$r' is not a Kokkos install with CUDA"
        [[ -x "$r/bin/nvcc_wrapper" ]] || die "ROLLERDEM_KOKKOS_CUDA_ROOT='$r' has no bin/nvcc_wrapper"
        KOKKOS_CUDA_ROOT_USED="$(cd "$r" && pwd)"
        note "using the CUDA Kokkos at $KOKKOS_CUDA_ROOT_USED"
        phase_end given
        return
    fi
    local prefix="$DEPS/kokkos-cuda"
    KOKKOS_CUDA_ROOT_USED="$prefix"
    if stamp_ok "$prefix" "$CUDA_RECIPE"; then
        note "Kokkos $KOKKOS_VERSION (CUDA+Serial) already installed in $prefix"
        phase_end cached
        return
    fi

    local pristine="$DEPS/src/kokkos-$KOKKOS_VERSION"
    local src="$DEPS/src/kokkos-$KOKKOS_VERSION-cuda"
    local bld="$DEPS/build/kokkos-cuda"
    if [[ ! -f "$src/.rollerdem-extracted" ]]; then
        extract_kokkos_tree "$pristine"
        rm -rf "$src"
        cp -a "$pristine" "$src"
    fi
    patch_kokkos_for_cuda13 "$src"
    rm -rf "$prefix" "$bld"
    local t0
    t0=$(date +%s)
    note "configuring Kokkos $KOKKOS_VERSION (CUDA+Serial, sm_80 + sm_90 code, Release, C++17) with $NVCC"
    PATH="$(dirname "$NVCC"):$PATH" cmake -S "$src" -B "$bld" \
        -DCMAKE_BUILD_TYPE=Release \
        -DCMAKE_INSTALL_PREFIX="$prefix" \
        -DCMAKE_CXX_COMPILER="$src/bin/nvcc_wrapper" \
        -DCMAKE_CXX_STANDARD=17 \
        -DCMAKE_CXX_FLAGS=-DKOKKOS_IMPL_HALF_TYPE_DEFINED \
        -DCMAKE_POSITION_INDEPENDENT_CODE=ON \
        -DKokkos_ENABLE_CUDA=ON \
        -DKokkos_ENABLE_CUDA_LAMBDA=ON \
        -DKokkos_ENABLE_SERIAL=ON \
        -DKokkos_ARCH_AMPERE80=ON \
        -DKokkos_ENABLE_TESTS=OFF \
        -DKokkos_ENABLE_EXAMPLES=OFF
    note "building and installing the CUDA Kokkos into $prefix (several minutes on 2 cores)"
    PATH="$(dirname "$NVCC"):$PATH" cmake --build "$bld" -j "$JOBS" --target install
    kokkos_has_backend "$prefix" CUDA || die "the Kokkos installed in $prefix has no KOKKOS_ENABLE_CUDA"
    [[ -x "$prefix/bin/nvcc_wrapper" ]] || die "no bin/nvcc_wrapper in $prefix"
    printf '%s' "$CUDA_RECIPE" >"$prefix/$STAMP_NAME"
    note "Kokkos (CUDA) configured, built and installed in $(($(date +%s) - t0)) s"
    rm -rf "$bld"
    phase_end ok
}

# ---------------------------------------------------------------- 4. the project
# Drops a build directory's CMake cache when it was configured with another Kokkos or compiler,
# so that find_package(Kokkos) and the compiler check start over.
forget_stale_cache() {   # $1 build dir, $2 Kokkos_ROOT, $3 compiler or ""
    local cache="$1/CMakeCache.txt" old
    [[ -f "$cache" ]] || return 0
    old="$(sed -n 's/^Kokkos_ROOT:[A-Z]*=//p' "$cache" | head -1)"
    if [[ "$old" != "$2" ]]; then
        note "$1 was configured with Kokkos_ROOT='$old': starting its configuration afresh"
        rm -rf "$cache" "$1/CMakeFiles"
        return 0
    fi
    if [[ -n "$3" ]]; then
        old="$(sed -n 's/^CMAKE_CXX_COMPILER:[A-Z]*=//p' "$cache" | head -1)"
        if [[ "$old" != "$3" ]]; then
            note "$1 was configured with CMAKE_CXX_COMPILER='$old': starting its configuration afresh"
            rm -rf "$cache" "$1/CMakeFiles"
        fi
    fi
}

build_project() {
    phase_begin build
    if [[ ! -f "$ROOT/CMakeLists.txt" ]]; then
        note "*** no CMakeLists.txt in $ROOT yet: project configure and build SKIPPED ***"
        phase_end "skipped: no CMakeLists.txt"
        return
    fi
    local extra=()
    read -r -a extra <<<"${ROLLERDEM_CMAKE_ARGS:-}"
    forget_stale_cache "$ROOT/build" "$KOKKOS_ROOT_USED" ""
    cmake -S "$ROOT" -B "$ROOT/build" \
        -DCMAKE_BUILD_TYPE=Release \
        -DKokkos_ROOT="$KOKKOS_ROOT_USED" \
        "${extra[@]}"
    cmake --build "$ROOT/build" -j "$JOBS"
    install_python_module
    phase_end ok
}

# `import rollerdem` for every python3 of this machine: a rollerdem.pth in Python's site folder naming the
# module's build folder (build/python/rollerdem, apps/python/CMakeLists.txt); the last checkout set up wins.
install_python_module() {
    local dir="$ROOT/build/python" site python3
    python3="$(sed -n 's/^ROLLERDEM_PYTHON_EXECUTABLE:FILEPATH=//p' "$ROOT/build/CMakeCache.txt" 2>/dev/null)"
    python3="${python3:-/usr/bin/python3}"
    if [[ ! -f "$dir/rollerdem/__init__.py" ]]; then
        note "no Python module in $dir (pybind11-dev missing?): import rollerdem not installed"
        return
    fi
    if [[ $EUID -eq 0 ]]; then
        site="$("$python3" -c 'import site; print(site.getsitepackages()[0])')"
    else
        site="$("$python3" -c 'import site; print(site.getusersitepackages())')"
    fi
    mkdir -p "$site"
    if [[ "$(cat "$site/rollerdem.pth" 2>/dev/null)" != "$dir" ]]; then
        echo "$dir" >"$site/rollerdem.pth"
        note "Python module installed: $site/rollerdem.pth -> $dir"
    fi
    (cd / && "$python3" -c 'import rollerdem') || die "$python3 cannot import rollerdem from $dir"
}

build_cuda_kernels() {
    phase_begin cuda-kernels
    if [[ ! -f "$ROOT/CMakeLists.txt" ]]; then
        note "*** no CMakeLists.txt in $ROOT yet: CUDA kernels compile check SKIPPED ***"
        phase_end "skipped: no CMakeLists.txt"
        return
    fi
    local extra=() k="$KOKKOS_CUDA_ROOT_USED"
    read -r -a extra <<<"${ROLLERDEM_CUDA_CMAKE_ARGS:-}"
    forget_stale_cache "$ROOT/build-cuda" "$k" "$k/bin/nvcc_wrapper"
    # -O0: this build checks what nvcc compiles, nothing runs it, and host optimisation is half of nvcc's time
    # (perf/gpu.sh's build-gpu/ is the optimised CUDA build)
    PATH="$(dirname "$NVCC"):$PATH" cmake -S "$ROOT" -B "$ROOT/build-cuda" \
        -DCMAKE_BUILD_TYPE=CompileCheck \
        "-DCMAKE_CXX_FLAGS_COMPILECHECK=-O0 -DNDEBUG" \
        -DKokkos_ROOT="$k" \
        -DCMAKE_CXX_COMPILER="$k/bin/nvcc_wrapper" \
        -DCMAKE_CXX_EXTENSIONS=OFF \
        -DROLLERDEM_KERNELS_ONLY=OFF \
        -DROLLERDEM_DISCOVER_TESTS=OFF \
        -DCMAKE_CXX_FLAGS=-DKOKKOS_IMPL_HALF_TYPE_DEFINED \
        "${extra[@]}"
    local targets="" want
    read -r -a want <<<"${ROLLERDEM_CUDA_TARGETS:-rollerdem rollerdem_bench rollerdem_floor}"
    [[ ! -f "$ROOT/build-cuda/Makefile" ]] || targets="$(make -s -C "$ROOT/build-cuda" help 2>/dev/null || true)"
    local t
    for t in "${want[@]}"; do
        if [[ -n "$targets" ]] && ! grep -Eq "^\.\.\. ${t}( |\$)" <<<"$targets"; then
            die "the project's CMakeLists.txt defines no target '${t}' in the CUDA build (ROLLERDEM_CUDA_TARGETS)"
        fi
    done
    # compiled, not run: CI has no GPU. The default skips the tests, which hold host code only and would add
    # 26 files of nvcc time; ROLLERDEM_CUDA_TARGETS=rollerdem_tests compiles them too (tests/main.cpp then
    # says there is no GPU and exits 0)
    PATH="$(dirname "$NVCC"):$PATH" cmake --build "$ROOT/build-cuda" -j "$JOBS" --target "${want[@]}"
    phase_end ok
}

# ---------------------------------------------------------------- main
install_packages
setup_kokkos
if [[ "$DEPS_ONLY" == 1 ]]; then
    note "ROLLERDEM_SETUP_DEPS_ONLY=1: not building the project"
else
    build_project
fi

CUDA_OK=0
if ((WANT_CUDA)); then
    if find_nvcc; then
        note "nvcc: $NVCC ($("$NVCC" --version | sed -n 's/.*release \([0-9.]*\).*/\1/p'))"
        setup_kokkos_cuda
        CUDA_OK=1
    else
        phase_begin kokkos-cuda
        echo
        echo "*** CUDA compile check SKIPPED: nvcc not found ***"
        echo "    (looked at \$ROLLERDEM_NVCC, on PATH and at /usr/local/cuda/bin/nvcc)"
        echo
        phase_end "skipped: nvcc not found"
    fi
    if ((CUDA_OK)) && [[ "$DEPS_ONLY" != 1 ]]; then
        build_cuda_kernels
    fi
fi

log "set-up done"
note "Kokkos:          $KOKKOS_ROOT_USED"
((CUDA_OK)) && note "CUDA Kokkos:     $KOKKOS_CUDA_ROOT_USED"
if [[ "$DEPS_ONLY" != 1 && -f "$ROOT/CMakeLists.txt" ]]; then
    note "build:           $ROOT/build"
    ((CUDA_OK)) && note "CUDA build:      $ROOT/build-cuda (compile check only)"
fi
exit 0
