#!/usr/bin/env bash
# Set up everything this repository needs, from a bare Debian machine with Python 3.11 and no ROS:
#   1. cmake, g++ and make (apt, only if one is missing): they compile the message typesupport;
#   2. .venv: a Python 3.11 venv with the exact versions of requirements.txt, ROS 2 Jazzy
#      included (PyPI wheels; the venv is a ROS prefix: .venv/share, .venv/lib, ...);
#   3. `colcon build` of msg_defs/ (eneat_interfaces) and of the repository root (eneat_ros) into
#      install/, the layout `ros2 run` and `ros2 launch` expect;
#   4. the same two packages into the venv itself (eneat_interfaces copied into the venv prefix,
#      eneat_ros as an editable install), so `.venv/bin/python` and `.venv/bin/eneat` work
#      without sourcing anything.
# Idempotent: each step records a hash of its inputs and is skipped while they are unchanged, so
# a second run takes about a second. Why each detail is as it is: shared/notes/ros-jazzy-from-pypi.md
# (the pitfalls are referred to by number below).
set -euo pipefail
trap 'echo "[setup] failed (line $LINENO, exit $?)" >&2' ERR

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
VENV="$ROOT/.venv"
SITE="$VENV/lib/python3.11/site-packages"

say() { echo "[setup] $*"; }
die() { echo "[setup] error: $*" >&2; exit 1; }

# Two set-ups at once (say test.sh and main.sh in two shells) would fight over .venv and build/.
exec 9>"$ROOT/.setup.lock"
flock 9

# Hash of the named files' contents and names (missing ones count as empty).
hash_files() {
    local f
    for f in "$@"; do
        printf '%s\n' "$f"
        if [ -f "$f" ]; then cat "$f"; fi
    done | sha256sum | cut -d' ' -f1
}

# --- 1. Compilers --------------------------------------------------------------------------------
missing=()
for tool in cmake g++ make; do
    command -v "$tool" >/dev/null || missing+=("$tool")
done
if [ ${#missing[@]} -gt 0 ]; then
    [ "$(id -u)" -eq 0 ] || die "missing ${missing[*]}: install them (apt-get install cmake g++ make)"
    say "installing ${missing[*]} with apt-get"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends cmake g++ make >/dev/null
fi

# --- 2. The venv ----------------------------------------------------------------------------------
# The ROS Jazzy wheels exist for CPython 3.11 only.
PYTHON="${PYTHON:-}"
if [ -z "$PYTHON" ]; then
    for candidate in python3.11 python3; do
        if command -v "$candidate" >/dev/null &&
           "$candidate" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; then
            PYTHON="$candidate"
            break
        fi
    done
fi
[ -n "$PYTHON" ] || die "Python 3.11 not found (the ROS 2 Jazzy wheels are cp311 only); set PYTHON=/path/to/python3.11"

# A venv whose interpreter no longer runs (Python removed or upgraded) is rebuilt from scratch.
if [ -d "$VENV" ] && ! "$VENV/bin/python" -S -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' 2>/dev/null; then
    say "removing unusable $VENV"
    rm -rf "$VENV"
fi
if [ ! -d "$VENV" ]; then
    say "creating $VENV with $("$PYTHON" --version)"
    "$PYTHON" -m venv "$VENV"
fi

pip_hash="$(hash_files requirements.txt)"
if [ "$(cat "$VENV/.setup-pip" 2>/dev/null)" != "$pip_hash" ]; then
    say "pip install -r requirements.txt (about a minute on a fresh machine)"
    # This machine's pip configuration names local package folders that may not exist; pip warns
    # once a package about each (hundreds of lines): drop those lines, keep everything else.
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --no-input \
        -r requirements.txt 2>&1 | { grep -v "^WARNING: Location 'file:.*' is ignored" || true; }
    echo "$pip_hash" > "$VENV/.setup-pip"
    rm -f "$VENV/.setup-interfaces" "$VENV/.setup-python"  # new ROS wheels: rebuild against them
fi

# --- 3 and 4. colcon build, and the venv copies -----------------------------------------------------
# Build environment: the venv's bin first on PATH, since cmake and rosidl run `python3` (pitfall 3),
# and the venv in AMENT_PREFIX_PATH, or rosidl finds no typesupport (pitfall 2). colcon warns that
# the venv "doesn't contain any 'local_setup.*' files": expected, the venv is not a colcon prefix.
built=""
build_env() {
    export VIRTUAL_ENV="$VENV"
    export PATH="$VENV/bin:$PATH"
    export AMENT_PREFIX_PATH="$VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
    export PYTHONDONTWRITEBYTECODE=1
}

# Proof that the venv works on its own (no sourcing): ROS, the messages, the package, `eneat`.
# (_ROS_WHEELS_BOOTSTRAP_COMPLETE too: inherited from a parent python, it would stop the wheels'
# bootstrapper from setting LD_LIBRARY_PATH, which is unset here.)
venv_check() {
    [ -x "$VENV/bin/eneat" ] || { echo "no $VENV/bin/eneat"; return 1; }
    env -u AMENT_PREFIX_PATH -u PYTHONPATH -u LD_LIBRARY_PATH -u _ROS_WHEELS_BOOTSTRAP_COMPLETE \
        "$VENV/bin/python" -c \
        'import rclpy, eneat_ros; from eneat_interfaces.msg import Genome, PopulationStats' 2>&1
}

# If it does not (say part of .venv was deleted) while the stamps say all is done, forget the
# stamps of the build steps so that they run again.
if ! venv_check >/dev/null; then
    rm -f "$VENV/.setup-interfaces" "$VENV/.setup-python"
    checked=""
else
    checked=yes
fi

# The packages are named by path (--paths), not found by scanning: colcon stops descending at a
# directory that is a package, and the repository root is one (eneat_ros), so a scan from here
# would never see msg_defs/. Each package is built exactly once, by its own invocation.

# eneat_interfaces: a plain (copying) install. `cmake --install --prefix` then copies the same
# build into the venv prefix (pitfall 4: there it needs no PYTHONPATH or LD_LIBRARY_PATH: the
# venv's lib is already on the library path that the ROS wheels' bootstrapper sets).
# (--symlink-install would bake install/ into the install script and defeat --prefix.)
iface_hash="$(hash_files requirements.txt scripts/setup.sh $(find msg_defs -type f | LC_ALL=C sort))"
if [ "$(cat "$VENV/.setup-interfaces" 2>/dev/null)" != "$iface_hash" ] ||
   [ ! -f install/eneat_interfaces/share/eneat_interfaces/package.xml ]; then
    say "colcon build eneat_interfaces (about 30 s)"
    (
        build_env
        colcon build --paths msg_defs --cmake-args -DBUILD_TESTING=OFF
        # Drop what an earlier build put in the venv, so a removed message does not linger there.
        rm -rf "$SITE/eneat_interfaces" "$SITE"/eneat_interfaces-*.egg-info \
               "$VENV/share/eneat_interfaces" "$VENV/include/eneat_interfaces" \
               "$VENV"/lib/libeneat_interfaces__*.so
        cmake --install build/eneat_interfaces --prefix "$VENV" >/dev/null
    )
    echo "$iface_hash" > "$VENV/.setup-interfaces"
    built=yes
fi

# eneat_ros: --symlink-install, so edits to eneat_ros/*.py and to config and launch files are
# live in install/ (setup.cfg puts the console scripts in install/eneat_ros/lib/eneat_ros/, where
# `ros2 run` looks: pitfall 7). A new or removed data file, or a changed setup.py, needs this step
# again: the hash is of those files and of the data files' names. The editable pip install gives
# the venv `import eneat_ros` and the plain `eneat` command (in .venv/bin) without sourcing
# anything; it installs no data files, so the venv does not claim to be eneat_ros's ROS prefix.
py_hash="$( (hash_files scripts/setup.sh package.xml setup.py setup.cfg
             { find resource config launch -type f 2>/dev/null || true; } | LC_ALL=C sort) | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$VENV/.setup-python" 2>/dev/null)" != "$py_hash" ] ||
   [ ! -f install/eneat_ros/share/eneat_ros/package.xml ] || [ ! -f install/setup.bash ]; then
    say "colcon build eneat_ros (a few seconds)"
    (
        build_env
        colcon build --paths . --symlink-install
        # (the warning filter drops setuptools' multi-line notice that this is an editable install)
        PYTHONWARNINGS="ignore:Editable installation" \
        "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --no-input \
            --no-deps --no-build-isolation --editable .
    )
    echo "$py_hash" > "$VENV/.setup-python"
    built=yes
fi

if [ -z "$checked" ] || [ -n "$built" ]; then
    if ! out="$(venv_check)"; then
        rm -f "$VENV/.setup-interfaces" "$VENV/.setup-python"   # so that the next run rebuilds
        die "the venv cannot run eneat_ros without sourcing:
$out"
    fi
fi
say "ready: .venv (python, eneat), install/ (source scripts/env.sh for the ROS environment)"
