#!/usr/bin/env bash
# Wheels for an offline GPU machine whose image has Python 3.12 with jax (CUDA), flax, optax,
# chex, orbax-checkpoint, numpy, scipy, tqdm, matplotlib and pandas but not the packages below:
# each at the version LOCK pins (default requirements/gpu.txt; requirements/gpu-mjx42.txt for
# mujoco-mjx 4.2), into DEST (default .whl/).
#   tools/device-wheels.sh [DEST] [LOCK]
# Then, there: python3 -m pip install --no-index --no-deps --target /tmp/site DEST/*.whl
# and PYTHONPATH=/tmp/site:$PWD. warp-lang's wheel is about 150 MB.
set -euo pipefail
dest=${1:-.whl}
lock=${2:-"$(dirname "$0")/../requirements/gpu.txt"}
missing="mujoco mujoco-core mujoco-mjx warp-lang brax distrax gymnasium farama-notifications
  glfw trimesh jaxopt ml-collections tensorboardx tfp-nightly dm-tree gast decorator"
mkdir -p "$dest"
for name in $missing; do
  pin=$(grep -i -E "^${name}==" "$lock" || true)
  [ -n "$pin" ] || pin=$name  # not locked (a dependency the image's packages bring): newest
  python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 \
    --implementation cp --platform manylinux_2_28_x86_64 --platform manylinux_2_27_x86_64 \
    --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 -d "$dest" "$pin"
done
du -sh "$dest"
