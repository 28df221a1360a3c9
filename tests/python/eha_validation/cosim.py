"""The co-simulation master: EhaController and EhaArmPlant in closed loop.

Coupling: Gauss-Seidel, controller first. At each communication point t_k = t0 + k·h:

1. the plant's outputs at t_k (y, v, pL, xv — the sampled measurement, through the sensors of
   :class:`Sensing`) and the demand at t_k (y_ref and its derivatives) are set on the
   controller's inputs;
2. ``controller.doStep(t_k, h)``: the controller samples those inputs and computes u, which it then
   holds over [t_k, t_k + h] (the sampling convention of the FMU contract);
3. u1, u2 (and, for the plant's ``paper`` load model, the demand at t_k) are set on the plant;
4. ``plant.doStep(t_k, h)`` integrates the plant over [t_k, t_k + h] with u held (zero-order hold);
5. the plant's outputs at t_{k+1} are read.

Because the controller is stepped first and its output u(t_k) is computed from the measurement at
t_k, the loop sees no extra delay beyond the zero-order hold of a sampled controller: this is the
same discrete-time loop as the native closed loop of the core library (sample, compute, hold,
integrate). A Jacobi master (both FMUs stepped from the values of the previous point) would instead
apply u(t_{k-1}) over [t_k, t_{k+1}], one extra sample of delay.

There is one master loop (:meth:`LoopPair.run`); what varies between runs — demand (the paper's
cases or a CSV), reference source, sensing (ideal or noisy, quantised, velocity not measured),
presets and parameters, a wall-clock limit — is a field of :class:`RunConfig`.

Performance: a run is 10⁵ steps × 2 FMUs. Every signal of a run lives in one preallocated
(n+1)×28 float64 record array whose column order is chosen so that each of the six FMI calls of a
step reads or writes one contiguous slice of the current row: the master passes raw addresses,
never builds ctypes arrays, and the record is the result (no copying). Time spent inside the FMI
calls (ctypes dispatch + native code) is measured per FMU with ``perf_counter_ns`` brackets; the
rest of the loop is the master's Python overhead.
"""

from __future__ import annotations

import ctypes
import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .demands import CsvDemand, Demand, SineCase
from .fmu import ExtractedFmu, FmuError, Slave, slave

# Record columns. Order matters: see the module docstring.
PLANT_EXTRA = ["a1", "a2", "theta1", "theta2", "FL1", "FL2", "d1", "d2"]
MEASURED = ["y1", "y2", "v1", "v2", "pL1", "pL2", "xv1", "xv2"]
DEMAND = ["y1_ref", "y2_ref", "y1_ref_der", "y2_ref_der", "y1_ref_der2", "y2_ref_der2"]
CONTROL = ["u1", "u2", "d1_hat", "d2_hat", "e1", "e2"]
COLUMNS = PLANT_EXTRA + MEASURED + DEMAND + CONTROL
COL = {name: i for i, name in enumerate(COLUMNS)}
NCOL = len(COLUMNS)

_P_OUT = slice(0, 16)  # plant GetReal: PLANT_EXTRA + MEASURED
_C_IN = slice(8, 22)  # controller SetReal: MEASURED + DEMAND
_C_OUT = slice(22, 28)  # controller GetReal: CONTROL
_P_IN = slice(16, 24)  # plant SetReal: DEMAND + u1, u2

#: Display labels of the controller enumeration's items, keyed by the FMU item names (the one
#: vocabulary of the FMUs, the native binaries' tables and CSVs, and this package): the one place
#: a report, figure legend or table reads a label from (``controller_label``). The items'
#: modelDescription descriptions are sentences, too long for a legend or a table cell. An item
#: the FMU adds later is shown by its own name.
CONTROLLER_LABELS = {
    "cdob_backstepping": "CDOB",
    "hdob_backstepping": "HDOB",
    "flatness_pidob": "Flatness+PIDOB",
    "robust_hinf": "Robust H∞",
}
#: The controller without a disturbance observer (its d̂ output is 0).
NO_OBSERVER = frozenset({"robust_hinf"})


def controller_label(name: str) -> str:
    return CONTROLLER_LABELS.get(name, name)


@dataclass(frozen=True)
class Sensing:
    """What the controller sees of the plant's measured outputs at each sample.

    Gaussian noise is added to the positions (m RMS) and load pressures (Pa RMS), then the
    positions are quantised to the nearest multiple of `position_quantum` (m; 0: not quantised).
    Without a velocity sensor the controller's v inputs are 0 and its ``velocity_source`` is
    ``estimated``. The spool positions pass unchanged.
    """

    name: str = "ideal"
    position_noise_rms: float = 0.0
    pressure_noise_rms: float = 0.0
    position_quantum: float = 0.0
    velocity_measured: bool = True

    @property
    def ideal(self) -> bool:
        return (
            self.position_noise_rms == 0.0
            and self.pressure_noise_rms == 0.0
            and self.position_quantum == 0.0
            and self.velocity_measured
        )

    def __post_init__(self) -> None:
        for f in ("position_noise_rms", "pressure_noise_rms", "position_quantum"):
            x = getattr(self, f)
            if not (math.isfinite(x) and x >= 0.0):
                raise ValueError(f"sensing {f} must be finite and ≥ 0, got {x!r}")


IDEAL_SENSING = Sensing()
#: A real rig's sensors: 1 µm RMS position noise, 0.05 bar RMS pressure noise, positions quantised
#: to 1 µm, no velocity sensor.
REALISTIC_SENSING = Sensing("realistic", 1e-6, 0.05e5, 1e-6, False)
SENSINGS = {s.name: s for s in (IDEAL_SENSING, REALISTIC_SENSING)}


@dataclass(frozen=True)
class RunConfig:
    """One closed-loop run. Enumeration fields hold item names of the FMUs' modelDescriptions."""

    controller: str
    demand: Demand
    load_model: str = "coupled"
    preset: str | None = None  #: None: coupled_arm on the coupled load model, paper on paper.
    step: float = 1e-4  #: communication step h (s).
    stop_time: float = 10.0
    reference_source: str | None = None  #: None: inputs for analytic demands, filtered for CSV.
    #: None: measured with a velocity sensor, estimated without (see :class:`Sensing`).
    velocity_source: str | None = None
    #: None: the FMU's default for analytic demands, dsc for CSV demands (see `effective_derivative_method`).
    derivative_method: str | None = None
    controller_params: dict = field(default_factory=dict)  #: extra parameters by name.
    #: False: set no controller parameter but `controller_params`, not even the law, preset and
    #: sources above: the run uses the controller FMU's start values (a pre-tuned FMU with a
    #: baked parameter set, see the README's "Shipping a pre-tuned controller FMU").
    set_controller: bool = True
    plant_params: dict = field(default_factory=dict)
    sensing: Sensing = IDEAL_SENSING
    sensing_seed: int = 1  #: seed of the sensor noise (numpy default_rng).
    timeout: float | None = None  #: wall-clock limit of the stepping loop (s), or None.

    @property
    def effective_preset(self) -> str:
        if self.preset is not None:
            return self.preset
        return "coupled_arm" if self.load_model == "coupled" else "paper"

    @property
    def effective_reference_source(self) -> str:
        if self.reference_source is not None:
            return self.reference_source
        return "inputs" if self.demand.analytic_derivatives else "filtered"

    @property
    def effective_velocity_source(self) -> str:
        if self.velocity_source is not None:
            return self.velocity_source
        return "measured" if self.sensing.velocity_measured else "estimated"

    @property
    def effective_derivative_method(self) -> str | None:
        """The α̇ method (Remark 4) the run asks for; None leaves the FMU's preset default.

        A CSV demand interpolated linearly has a kink at every sample; the one-sample backward
        difference of the virtual controls turns those kinks into a valve-voltage ripple at the
        file's sample rate (measured: 5.9 V peak-to-peak at 100 Hz with a 10 ms file, CDOB on the
        coupled arm), which the dynamic-surface filters smooth (0.36 V) at the same tracking error
        (2.4 µm against 2.1 µm). CSV runs therefore use dsc unless told otherwise.
        """
        if self.derivative_method is not None:
            return self.derivative_method
        return None if self.demand.analytic_derivatives else "dsc"

    @property
    def has_observer(self) -> bool:
        return self.controller not in NO_OBSERVER

    @property
    def key(self) -> str:
        """File-name-safe identifier of the run."""
        parts = [self.load_model, self.demand.name, self.controller, f"h{self.step:g}"]
        if self.preset is not None and self.preset != ("coupled_arm" if self.load_model == "coupled" else "paper"):
            parts.append("preset-" + self.preset)
        if self.velocity_source is not None:
            parts.append("v-" + self.velocity_source)
        if self.derivative_method is not None:
            parts.append("dm-" + self.derivative_method)
        if not self.sensing.ideal:
            parts.append("sensing-" + self.sensing.name)
        return "_".join(parts)

    def describe(self) -> str:
        sens = "" if self.sensing.ideal else f" sensing={self.sensing.name}"
        return (
            f"{self.load_model:7s} {self.demand.name:8s} {self.controller:18s} "
            f"preset={self.effective_preset:11s} h={self.step:g}s{sens}"
        )

    def with_(self, **kw) -> RunConfig:
        return replace(self, **kw)

    def controller_parameters(self) -> dict[str, float | int | str]:
        if not self.set_controller:
            return dict(self.controller_params)
        p: dict[str, float | int | str] = {
            "controller": self.controller,
            "preset": self.effective_preset,
            "reference_source": self.effective_reference_source,
            "velocity_source": self.effective_velocity_source,
        }
        if self.effective_derivative_method is not None:
            p["derivative_method"] = self.effective_derivative_method
        p.update(self.controller_params)
        return p

    def plant_parameters(self, y_start: np.ndarray) -> dict[str, float | int | str]:
        # Start at rest on the demand, as the paper's sinusoids do at t = 0 (mid-stroke).
        p: dict[str, float | int | str] = {
            "load_model": self.load_model,
            "y1_start": float(y_start[0]),
            "y2_start": float(y_start[1]),
        }
        p.update(self.plant_params)
        return p


@dataclass
class Timing:
    """Where the wall time of a run went (s)."""

    steps: int
    total: float  #: the stepping loop, wall clock.
    controller: float  #: inside the controller's SetReal/DoStep/GetReal calls.
    plant: float  #: inside the plant's SetReal/DoStep/GetReal calls.
    setup: float  #: reset/instantiate, parameters, initialisation (both FMUs).
    call_floor: float = float("nan")  #: cost of one FMI call that does no work (s), see `call_floor`.

    @property
    def python(self) -> float:
        """Master overhead: the loop's wall time not spent inside an FMI call."""
        return self.total - self.controller - self.plant

    def per_step_us(self) -> dict[str, float]:
        n = max(self.steps, 1)
        return {
            "total": 1e6 * self.total / n,
            "controller": 1e6 * self.controller / n,
            "plant": 1e6 * self.plant / n,
            "python": 1e6 * self.python / n,
            "dispatch": 1e6 * 6 * self.call_floor,
        }


@dataclass
class Result:
    """A finished run: the record (rows t_0..t_n; the control columns of row n are not computed)."""

    config: RunConfig
    t: np.ndarray
    rec: np.ndarray
    timing: Timing
    u_max: float
    messages: list[str]
    end_stops: tuple[float, float] | None = None  #: the plant's end-stop positions (m), if it has them.

    def col(self, name: str) -> np.ndarray:
        return self.rec[:, COL[name]]


class RunTimeout(RuntimeError):
    """The stepping loop exceeded the run's wall-clock limit (:attr:`RunConfig.timeout`)."""


def _vr_array(vrs: list[int]):
    arr = (ctypes.c_uint * len(vrs))(*vrs)
    return arr, ctypes.addressof(arr), len(vrs)


def time_grid(cfg: RunConfig) -> np.ndarray:
    h = float(cfg.step)
    if not (h > 0 and np.isfinite(h)):
        raise ValueError(f"communication step must be positive and finite, got {h}")
    n = int(round(cfg.stop_time / h))
    if n < 1 or abs(n * h - cfg.stop_time) > 1e-9 * max(1.0, cfg.stop_time):
        raise ValueError(f"stop time {cfg.stop_time} s is not a whole number of steps of {h} s")
    return np.arange(n + 1, dtype=float) * h


class LoopPair:
    """A controller instance and a plant instance, reused run after run (fmi2Reset in between).

    :func:`run` makes a fresh pair for one run; the robustness study keeps one pair per worker.
    """

    def __init__(self, controller_fmu: ExtractedFmu, plant_fmu: ExtractedFmu):
        # FMI 2.0 or FMI 3.0 FMUs, as their modelDescriptions say: the master is the same.
        self.ctrl = slave(controller_fmu, "controller")
        self.plant = slave(plant_fmu, "plant")
        self.runs = 0
        try:
            self.ctrl.instantiate()
            self.plant.instantiate()
        except Exception:
            self.close()
            raise
        vr_p_out = [self.plant.vr(nm) for nm in PLANT_EXTRA + MEASURED]
        vr_p_in = [self.plant.vr(nm) for nm in DEMAND + ["u1", "u2"]]
        vr_c_in = [self.ctrl.vr(nm) for nm in MEASURED + DEMAND]
        vr_c_out = [self.ctrl.vr(nm) for nm in CONTROL]
        self._vrs = [_vr_array(v) for v in (vr_p_out, vr_p_in, vr_c_in, vr_c_out)]
        self._call_floor: float | None = None

    def close(self) -> None:
        self.ctrl.unload()
        self.plant.unload()

    def __enter__(self) -> LoopPair:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def run(self, cfg: RunConfig) -> Result:
        """Run one closed loop from t = 0 to cfg.stop_time with communication step cfg.step."""
        ctrl, plant = self.ctrl, self.plant
        t = time_grid(cfg)
        h = float(cfg.step)
        rec = np.zeros((len(t), NCOL), dtype=np.float64)
        rec[:, COL["y1_ref"] : COL["y1_ref"] + 6] = cfg.demand.sample(t)

        t_setup = time.perf_counter()
        if self.runs > 0:
            ctrl.reset()
            plant.reset()
        self.runs += 1
        plant.start(0.0, cfg.stop_time)
        plant.set_parameters(cfg.plant_parameters(rec[0, COL["y1_ref"] : COL["y1_ref"] + 2]))
        plant.exit_initialization()
        stops = None
        if plant.has("end_stop1") and plant.has("end_stop2"):
            stops = tuple(plant.get_reals(["end_stop1", "end_stop2"]))
        ctrl.start(0.0, cfg.stop_time)
        ctrl.set_parameters(cfg.controller_parameters())
        u_max = ctrl.get_reals(["u_max"])[0] if ctrl.has("u_max") else 10.0
        ctrl.exit_initialization()
        setup = time.perf_counter() - t_setup

        tc, tp, total = self._loop(rec, t, h, cfg)
        if self._call_floor is None:
            self._call_floor = call_floor(ctrl)
        timing = Timing(steps=len(t) - 1, total=total, controller=tc, plant=tp, setup=setup, call_floor=self._call_floor)
        ctrl.terminate()
        plant.terminate()
        return Result(cfg, t, rec, timing, u_max, ctrl.messages + plant.messages, stops)

    def _loop(self, rec: np.ndarray, t: np.ndarray, h: float, cfg: RunConfig) -> tuple[float, float, float]:
        ctrl, plant = self.ctrl, self.plant
        (_, p_po, n_po), (_, p_pi, n_pi), (_, p_ci, n_ci), (_, p_co, n_co) = self._vrs
        n = len(t) - 1
        base, row = rec.ctypes.data, rec.strides[0]
        off_po, off_pi, off_ci, off_co = (8 * s.start for s in (_P_OUT, _P_IN, _C_IN, _C_OUT))
        c, p = ctrl.component, plant.component
        c_set, c_get, c_step = ctrl.set_real, ctrl.get_real, ctrl.do_step
        p_set, p_get, p_step = plant.set_real, plant.get_real, plant.do_step
        clock = time.perf_counter_ns

        # With non-ideal sensing the controller reads its own buffer (sensed measurement, then the
        # demand); the record keeps the true signals.
        sense = None
        if not cfg.sensing.ideal:
            sense, cin = _sensor(cfg, rec)
            cbase, crow = cin.ctypes.data, cin.strides[0]
        deadline = math.inf if cfg.timeout is None else clock() + cfg.timeout * 1e9

        # Plant outputs at t_0 (after initialisation) into row 0.
        st = p_get(p, p_po, n_po, base + off_po)
        if st > 1:
            raise plant.error("fmi2GetReal(outputs) at t = 0", st)

        times = t.tolist()
        tc = tp = 0
        start = clock()
        for k in range(n):
            tk = times[k]
            addr = base + k * row
            if sense is None:
                cin_addr = addr + off_ci
            else:
                sense(k)
                cin_addr = cbase + k * crow
            c0 = clock()
            s1 = c_set(c, p_ci, n_ci, cin_addr)
            s2 = c_step(c, tk, h, 1)
            s3 = c_get(c, p_co, n_co, addr + off_co)
            c1 = clock()
            s4 = p_set(p, p_pi, n_pi, addr + off_pi)
            s5 = p_step(p, tk, h, 1)
            s6 = p_get(p, p_po, n_po, addr + row + off_po)
            c2 = clock()
            tc += c1 - c0
            tp += c2 - c1
            if s1 | s2 | s3 | s4 | s5 | s6 > 1:
                _raise_step_error(ctrl, plant, tk, (s1, s2, s3, s4, s5, s6))
            if k & 1023 == 0 and c2 > deadline:
                raise RunTimeout(f"wall-clock limit of {cfg.timeout:g} s reached at t = {tk:.6g} s")
        total = clock() - start
        return tc * 1e-9, tp * 1e-9, total * 1e-9


def _sensor(cfg: RunConfig, rec: np.ndarray):
    """(sense(k), buffer): sense(k) writes the controller's inputs of step k into the buffer."""
    s = cfg.sensing
    n1 = rec.shape[0]
    nm = len(MEASURED)
    rng = np.random.default_rng(cfg.sensing_seed)
    noise = np.zeros((n1, nm))
    noise[:, 0:2] = s.position_noise_rms * rng.standard_normal((n1, 2))
    noise[:, 4:6] = s.pressure_noise_rms * rng.standard_normal((n1, 2))
    gain = np.ones(nm)
    if not s.velocity_measured:
        gain[2:4] = 0.0  # no velocity sensor: the inputs carry nothing
    cin = np.zeros((n1, _C_IN.stop - _C_IN.start))
    cin[:, nm:] = rec[:, COL["y1_ref"] : COL["y1_ref"] + len(DEMAND)]
    meas = rec[:, _C_IN.start : _C_IN.start + nm]
    cmeas = cin[:, :nm]
    cpos = cin[:, 0:2]
    q = s.position_quantum
    mul, add, rint, div = np.multiply, np.add, np.rint, np.divide

    def sense(k: int) -> None:
        out = cmeas[k]
        mul(meas[k], gain, out=out)
        add(out, noise[k], out=out)
        if q > 0.0:
            pos = cpos[k]
            div(pos, q, out=pos)
            rint(pos, out=pos)
            mul(pos, q, out=pos)

    return sense, cin


def run(cfg: RunConfig, controller_fmu: ExtractedFmu, plant_fmu: ExtractedFmu) -> Result:
    """Run one closed loop on fresh instances of the two FMUs."""
    with LoopPair(controller_fmu, plant_fmu) as pair:
        return pair.run(cfg)


def call_floor(slave: Slave, batches: int = 7, calls: int = 3000) -> float:
    """Wall time of one fmi2GetReal of zero variables through the same ctypes prototype (s).

    The native side of such a call is only the FMU's state and pointer checks, so this is the
    floor that ctypes dispatch puts under every FMI call of the loop (6 per step): it is counted
    inside the FMU brackets of :class:`Timing`, and this figure lets the report separate it. The
    minimum over several batches is taken, so that time-slicing on a busy machine does not count.
    NaN if the FMU refuses an empty request.
    """
    vr = (ctypes.c_uint * 1)(0)
    buf = (ctypes.c_double * 1)()
    pv, pb = ctypes.addressof(vr), ctypes.addressof(buf)
    get, c = slave.get_real, slave.component
    if get(c, pv, 0, pb) != 0:
        return float("nan")
    clock = time.perf_counter_ns
    best_calls = best_bare = math.inf
    for _ in range(batches):
        t0 = clock()
        for _ in range(calls):
            get(c, pv, 0, pb)
        t1 = clock()
        for _ in range(calls):  # the bare loop, subtracted
            pass
        t2 = clock()
        best_calls = min(best_calls, t1 - t0)
        best_bare = min(best_bare, t2 - t1)
    return max(0.0, (best_calls - best_bare) * 1e-9 / calls)


def _raise_step_error(ctrl, plant, tk, statuses):
    names = [
        (ctrl, "controller fmi2SetReal"),
        (ctrl, "controller fmi2DoStep"),
        (ctrl, "controller fmi2GetReal"),
        (plant, "plant fmi2SetReal"),
        (plant, "plant fmi2DoStep"),
        (plant, "plant fmi2GetReal"),
    ]
    for (who, what), st in zip(names, statuses, strict=True):
        if st > 1:
            raise who.error(f"{what} at t = {tk:.6g} s", st)
    raise FmuError(f"step at t = {tk} failed with statuses {statuses}")


def make_config(
    controller: str,
    case: int | None = 1,
    csv: str | None = None,
    load_model: str = "coupled",
    **kw,
) -> RunConfig:
    """Convenience constructor: a paper case (or a CSV demand) and names for the rest."""
    demand: Demand = CsvDemand(csv) if csv else SineCase(int(case or 1))
    if isinstance(kw.get("sensing"), str):
        kw["sensing"] = SENSINGS[kw["sensing"]]
    return RunConfig(controller=controller, demand=demand, load_model=load_model, **kw)
