#!/usr/bin/env bash
# Installs everything simgrasp needs on a fresh Debian 12 machine, idempotently.
#
#   scripts/setup.sh            what the command line needs (below)
#   scripts/setup.sh --python   that, then the Python bindings: a virtual environment in
#                               .deps/python (python/requirements.txt: PyTorch 2.11.0 and its CUDA
#                               libraries, ~4.6 GB, numpy, gymnasium, pytest, maturin) with
#                               simgrasp built from python/ and installed into it
#
#   - Debian packages: a C++ compiler for the libtorch wrapper, Mesa's Vulkan drivers (lavapipe)
#     so that the renderer works headless on machines without a GPU, and Chromium, in which a test
#     loads the batch report page headless (and `docs/` screenshots are taken);
#   - on Debian 12, Mesa 25 from bookworm-backports in place of bookworm's 22.3: the same image
#     bytes, 5-11 % faster frames on lavapipe (docs/render.md#which-mesa); if the backport
#     cannot be installed, bookworm's Mesa stays and setup says so;
#   - libtorch 2.11.0, taken from the PyPI wheel `torch==2.11.0` (tch 0.24 needs exactly 2.11.0), into
#     .deps/torch-2.11.0 inside the project, and the stable link `.libtorch` that .cargo/config.toml
#     points LIBTORCH at.
#
# The CPU install (default) takes the torch wheel and the two CUDA runtime libraries libtorch_cpu links
# against (~1.3 GB). SIMGRASP_TORCH=cuda takes the full wheel with all its nvidia-* packages (~4.7 GB) so
# the same binary runs on a GPU. A second run finds the stamp file and returns at once.
set -euo pipefail

with_python=0
case "${1:-}" in
  "") ;;
  --python) with_python=1 ;;
  *) echo "setup: unknown argument '$1' (the only one is --python)" >&2; exit 2 ;;
esac

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"

torch_version="2.11.0"
flavour="${SIMGRASP_TORCH:-cpu}"
case "$flavour" in
  cpu | cuda) ;;
  *) echo "setup: SIMGRASP_TORCH must be 'cpu' or 'cuda', not '$flavour'" >&2; exit 2 ;;
esac
deps_dir="$root/.deps/torch-$torch_version-$flavour"
stamp="$deps_dir/.installed"

say() { echo "setup: $*" >&2; }

# --- Debian packages -------------------------------------------------------------------------------
apt_packages=(g++ python3 python3-pip python3-venv ca-certificates mesa-vulkan-drivers chromium)
missing=()
sudo_cmd=()
[ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
for pkg in "${apt_packages[@]}"; do
  # python3/pip may come from elsewhere (pyenv); only what cannot be found is installed.
  case "$pkg" in
    python3) command -v python3 >/dev/null 2>&1 && continue ;;
    python3-venv) python3 -c "import ensurepip, venv" >/dev/null 2>&1 && continue ;;
    python3-pip) python3 -m pip --version >/dev/null 2>&1 && continue ;;
    g++) command -v g++ >/dev/null 2>&1 && continue ;;
  esac
  dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  say "installing Debian packages: ${missing[*]}"
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# --- Mesa 25 from bookworm-backports (Debian 12 only) --------------------------------------------
# lavapipe 25.0 renders simgrasp's frames bit for bit as 22.3 does, in 5-11 % less time.
mesa_wanted="25.0"
mesa_now="$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null || true)"
codename="$( (. /etc/os-release && echo "${VERSION_CODENAME:-}") 2>/dev/null || true)"
if [ "$codename" = bookworm ] && [ -n "$mesa_now" ] && dpkg --compare-versions "$mesa_now" lt "$mesa_wanted"; then
  backports_list=/etc/apt/sources.list.d/simgrasp-bookworm-backports.sources
  if ! grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/; then
    say "adding bookworm-backports to apt's sources ($backports_list)"
    printf '%s\n' "Types: deb" "URIs: http://deb.debian.org/debian" "Suites: bookworm-backports" \
      "Components: main" "Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg" |
      "${sudo_cmd[@]}" tee "$backports_list" >/dev/null
  fi
  say "installing mesa-vulkan-drivers from bookworm-backports (now $mesa_now)"
  if "${sudo_cmd[@]}" apt-get update -qq &&
    DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends \
      -t bookworm-backports mesa-vulkan-drivers; then
    say "mesa-vulkan-drivers $(dpkg-query -W -f='${Version}' mesa-vulkan-drivers)"
  else
    say "warning: Mesa from bookworm-backports could not be installed; keeping $mesa_now (the same images, slower frames)"
  fi
fi

# --- libtorch from the PyPI wheel ------------------------------------------------------------------
if [ ! -f "$stamp" ]; then
  say "installing libtorch $torch_version ($flavour) from the PyPI torch wheel into ${deps_dir#"$root"/}"
  rm -rf "$deps_dir"
  mkdir -p "$deps_dir"
  pip_args=(install --quiet --disable-pip-version-check --no-warn-script-location --root-user-action=ignore --target "$deps_dir")
  # pip refuses --target with PEP 668 "externally managed" system Pythons unless told otherwise.
  if python3 -m pip install --help 2>/dev/null | grep -q -- '--break-system-packages'; then
    pip_args+=(--break-system-packages)
  fi
  if [ "$flavour" = cpu ]; then
    # libtorch_cpu.so needs only libcudart.so.13 and libcupti.so.13 (found through the wheel's RPATH).
    python3 -m pip "${pip_args[@]}" --no-deps \
      "torch==$torch_version" nvidia-cuda-runtime==13.0.96 nvidia-cuda-cupti==13.0.85
  else
    python3 -m pip "${pip_args[@]}" "torch==$torch_version"
  fi
  test -f "$deps_dir/torch/lib/libtorch_cpu.so" || { say "libtorch_cpu.so missing after install"; exit 1; }
  touch "$stamp"
fi

# The stable path .cargo/config.toml names; relinked only when it points elsewhere.
target="$deps_dir/torch"
if [ "$(readlink .libtorch 2>/dev/null || true)" != "$target" ]; then
  ln -sfn "$target" .libtorch
fi

# --- The Python bindings (--python) ----------------------------------------------------------------
# Built from python/ with `pip install ./python` (maturin, in the environment, without build
# isolation), which compiles into this checkout's target/ with the one release profile: cargo
# finds rapier, wgpu and libtorch's wrapper already built and compiles the bindings crate.
if [ "$with_python" = 1 ]; then
  venv="$root/.deps/python"
  pystamp="$venv/.installed"
  wanted="$(sha256sum python/requirements.txt | cut -c1-16)"
  if [ "$(cat "$pystamp" 2>/dev/null || true)" != "$wanted" ]; then
    say "making the Python environment .deps/python (python/requirements.txt; PyTorch's wheel is ~4.6 GB)"
    rm -rf "$venv"
    python3 -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-cache-dir -r python/requirements.txt
    echo "$wanted" > "$pystamp"
  fi
  say "building the bindings into .deps/python (pip install ./python)"
  # maturin's build hook runs `maturin` from PATH: the environment's.
  PATH="$venv/bin:$PATH" "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    --no-build-isolation --no-deps --force-reinstall ./python
fi
