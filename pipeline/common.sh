# Shared by the pipeline scripts: install Debian's packages the project needs (only when missing) and
# build the project (Release) into build/. Source it; it does not change the caller's options.
GALAXYVDB_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
GALAXYVDB_BUILD=${GALAXYVDB_BUILD:-$GALAXYVDB_ROOT/build}

GALAXYVDB_PACKAGES=(
  build-essential cmake pkg-config python3
  libopenvdb-dev libnanovdb-dev libopenvdb-tools libboost-iostreams-dev
  libopenimageio-dev openimageio-tools libopenexr-dev
  libopencolorio-dev opencolorio-tools
  libglm-dev libtbb-dev libcli11-dev nlohmann-json3-dev
  libcfitsio-dev glslang-tools libgtest-dev libbenchmark-dev
  libepoxy-dev libegl-dev libglfw3-dev libegl-mesa0 libgl1-mesa-dri xvfb xauth
  ffmpeg chromium  # fly-by movies; the pages' tests in a real browser
  blender python3-openvdb python3-numpy python3-openimageio
  libtomlplusplus-dev slurm-wlm munge  # batch: the catalogue (TOML) and the Slurm test's cluster
)

galaxyvdb_install() {
  local missing=()
  for p in "${GALAXYVDB_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "galaxyvdb: installing ${missing[*]}" >&2
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo=sudo
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
}

galaxyvdb_build() {
  cmake -S "$GALAXYVDB_ROOT" -B "$GALAXYVDB_BUILD" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  cmake --build "$GALAXYVDB_BUILD" -j "$(nproc)"
}

# Benches: how many cores other processes kept busy on average while the bench ran (0: undisturbed). Call
# galaxyvdb_busy_start before the timed runs and galaxyvdb_foreign_cores after them (it prints the figure); the
# bench's own commands count as its own (its shell's children's CPU time).
_galaxyvdb_busy() { awk '/^cpu / { print $2 + $3 + $4 + $7 + $8 + $9 }' /proc/stat; }
_galaxyvdb_mine() { awk '{ sub(/^.*\) /, ""); print $14 + $15 }' "/proc/$$/stat"; }
galaxyvdb_busy_start() { _GALAXYVDB_B0=$(_galaxyvdb_busy); _GALAXYVDB_C0=$(_galaxyvdb_mine); _GALAXYVDB_W0=$(date +%s.%N); }
galaxyvdb_foreign_cores() {
  local b1 c1 w1
  b1=$(_galaxyvdb_busy); c1=$(_galaxyvdb_mine); w1=$(date +%s.%N)
  awk -v b="$((b1 - _GALAXYVDB_B0))" -v c="$((c1 - _GALAXYVDB_C0))" -v w0="$_GALAXYVDB_W0" -v w1="$w1" -v hz="$(getconf CLK_TCK)" \
    'BEGIN { f = (b - c) / hz / (w1 - w0); printf "%.2f", f < 0 ? 0 : f }'
}
