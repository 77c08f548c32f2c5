#!/usr/bin/env bash
# The wheels a GPU machine without a package index needs to import sloshsph, beside the
# numpy, numba, numba-cuda, scipy, xarray, matplotlib and rich its image already holds
# (docs/gpu.md, "The first check on a GPU machine"): pydantic and its parts, netCDF4 and
# cftime, tomli-w. The versions are this environment's, so the device imports what the
# tests here ran; CPython 3.12 on x86-64 Linux unless GPU_PYTHON says another version.
#
#   scripts/gpu_bundle.sh [FOLDER]        # default gpu-wheels/ (ignored by git), ~14 MB
#
# then, on the GPU machine, from the repository's root:
#   python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site gpu-wheels/*.whl
#   PYTHONPATH=/tmp/site:src python3 benchmarks/gpu_check.py
set -euo pipefail
cd "$(dirname "$0")/.."
folder=${1:-gpu-wheels}
python=${PYTHON:-.venv/bin/python}
packages=(pydantic pydantic_core annotated-types typing-inspection typing_extensions
          netCDF4 cftime tomli_w)
pins=()
for p in "${packages[@]}"; do
    v=$("$python" -c "import importlib.metadata as m, sys; print(m.version(sys.argv[1]))" "$p")
    pins+=("$p==$v")
done
rm -rf "$folder"
mkdir -p "$folder"
platforms=()
for p in manylinux_2_28_x86_64 manylinux_2_27_x86_64 manylinux_2_17_x86_64 manylinux2014_x86_64 \
         manylinux1_x86_64; do
    platforms+=(--platform "$p")
done
"$python" -m pip download -q --no-deps --only-binary=:all: --python-version "${GPU_PYTHON:-3.12}" \
    --implementation cp "${platforms[@]}" -d "$folder" "${pins[@]}"
ls "$folder"
du -sh "$folder"
