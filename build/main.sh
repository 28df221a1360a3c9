#!/usr/bin/env bash
# The main job (README's first command): builds both FMUs, sets up the Python environment with
# fmpy (target/venv, pinned by build/requirements.txt), then co-simulates the controller FMU
# against the plant FMU for every controller, demand case and load model, prints the results
# table and writes it with the plots to target/validation/. Extra arguments go to the validation
# program, `eha-validation` (see `build/main.sh --help`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$(pwd)
# shellcheck source=build/env.sh
source build/env.sh

step "toolchain"
require_cargo

step "packaging the FMUs (target/fmu)"
package_fmus "$root"

step "Python environment (target/venv)"
ensure_venv "$root"

export EHA_FMU_DIR="$root/target/fmu"
step "validation: controller FMU x plant FMU in fmpy"
"$root/target/venv/bin/eha-validation" "$@"

step "done in $((SECONDS - EHA_T0)) s"
