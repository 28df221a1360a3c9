#!/usr/bin/env bash
# The main job (README's first command): builds both FMUs, sets up the Python environment with
# fmpy (target/venv, pinned by build/requirements.txt), then co-simulates the controller FMU
# against the plant FMU for every controller, demand case and load model, prints the results
# table and writes it with the plots to target/validation/, then runs the native robustness
# envelope (the one in tests/python/studies/default.toml) and Monte Carlo (`eha-robustness`:
# target/robustness/corners.csv, montecarlo.csv, run.json; then `python -m
# eha_validation.robustness_report` renders report.md and montecarlo_max_error.png; `python -m
# eha_validation.noise_paths`: target/robustness/noise_paths/report.md, where the valve noise
# enters), the observer structures under realistic sensing
# (`eha-observer`: target/observer/observer.md, observer.csv) and the small default robustness study
# (tests/python/studies/default.toml, run afresh each time with the FMUs just built: results in
# target/study/default/). Extra arguments go
# to the validation program, `eha-validation` (see `build/main.sh --help`), and then the study is
# not run; `build/main.sh study STUDY.toml [options]` runs only that study, and `build/main.sh hinf`
# only the H-infinity synthesis script (build/hinf/synthesise.py in its own pinned venv).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$(pwd)
# shellcheck source=build/env.sh
source build/env.sh

if [ "${1:-}" = "hinf" ]; then
    # Re-derives the synthesised H-infinity coefficients (HinfGains::synthesised); needs no FMU.
    step "H-infinity synthesis: build/hinf/synthesise.py (target/hinf-venv)"
    ensure_pinned_venv "$root/target/hinf-venv" "$root/build/hinf/requirements.txt"
    "$root/target/hinf-venv/bin/python" build/hinf/synthesise.py "${@:2}"
    step "done in $((SECONDS - EHA_T0)) s"
    exit 0
fi

step "toolchain"
require_cargo

step "packaging the FMUs (target/fmu)"
package_fmus "$root"

step "Python environment (target/venv)"
ensure_venv "$root"

export EHA_FMU_DIR="$root/target/fmu"
if [ "${1:-}" = "study" ]; then
    step "robustness study: ${*:2}"
    "$root/target/venv/bin/eha-validation" "$@"
else
    step "validation: controller FMU x plant FMU in fmpy"
    "$root/target/venv/bin/eha-validation" "$@"
    if [ "$#" -eq 0 ]; then
        step "robustness envelope and Monte Carlo, native: eha-robustness (target/robustness)"
        cargo run --quiet --release --locked -p eha-lab --bin eha-robustness -- --out "$root/target/robustness" \
            --study "$root/tests/python/studies/default.toml"
        # eha-robustness writes the data (CSVs, run.json); one renderer writes report.md and the figure.
        "$root/target/venv/bin/python" -m eha_validation.robustness_report --dir "$root/target/robustness"
        step "where the valve noise enters, native: eha-robustness --noise/--set (target/robustness/noise_paths)"
        "$root/target/venv/bin/python" -m eha_validation.noise_paths --dir "$root/target/robustness/noise_paths" \
            --threads 2 >/dev/null
        step "observer structures under realistic sensing, native: eha-observer (target/observer)"
        cargo run --quiet --release --locked -p eha-lab --bin eha-observer -- --out "$root/target/observer" >/dev/null
        step "robustness study tests/python/studies/default.toml (target/study/default)"
        "$root/target/venv/bin/eha-validation" study tests/python/studies/default.toml --restart
        step "second engine: the SSP (target/ssp/EhaArmClosedLoop.ssp) in libcosim beside fmpy"
        "$root/target/venv/bin/python" "$root/tests/python/ssp_engines.py"
    fi
fi

step "done in $((SECONDS - EHA_T0)) s"
