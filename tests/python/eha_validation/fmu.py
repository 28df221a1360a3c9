"""Loading the packaged FMUs and calling them with as little Python overhead as possible.

fmpy's :class:`fmpy.fmi2.FMU2Slave` does the loading, instantiation and initialisation; for the
per-step calls (fmi2SetReal / fmi2DoStep / fmi2GetReal, 6 per communication step, 10⁵ steps per
run) :class:`Slave` binds its own ctypes prototypes of the same symbols with ``c_void_p``
arguments, so that the master can pass raw addresses into preallocated NumPy buffers: no ctypes
array is built, no list is converted and no Python wrapper runs per call. Status codes are checked
by the master (anything above fmi2Warning aborts the run with the FMU's logged messages).

Enumeration parameters are set by item name (``controller = "robust_hinf"``): the codes come from
the FMU's own modelDescription, never from a copy in this package.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from ctypes import CFUNCTYPE, addressof, c_bool, c_double, c_int, c_size_t, c_void_p
from dataclasses import dataclass
from pathlib import Path

import fmpy
from fmpy import fmi2, fmi3
from fmpy.model_description import ModelDescription

#: modelIdentifiers fixed by the FMU interface contract.
CONTROLLER_ID = "EhaController"
PLANT_ID = "EhaArmPlant"

#: Where the packaged FMUs are looked for when neither an option nor $EHA_FMU_DIR says otherwise
#: (relative to the working directory: the repository root for build/main.sh and build/test.sh).
DEFAULT_FMU_DIR = Path("target") / "fmu"


class FmuError(RuntimeError):
    """An FMU is missing, cannot be loaded, or answered an FMI call with an error.

    `status` is the FMI status of the failing call (2 Discard, 3 Error, 4 Fatal) when there was one.
    """

    def __init__(self, message: str, status: int | None = None):
        super().__init__(message)
        self.status = status


def fmu_dir(directory: str | Path | None = None) -> Path:
    """Folder holding the packaged FMUs: `directory`, else ``$EHA_FMU_DIR``, else ``target/fmu``."""
    if directory is not None:
        return Path(directory).resolve()
    env = os.environ.get("EHA_FMU_DIR")
    return Path(env).resolve() if env else DEFAULT_FMU_DIR.resolve()


def fmu_paths(directory: str | Path | None = None) -> tuple[Path, Path]:
    """Paths of (EhaController.fmu, EhaArmPlant.fmu); raise :class:`FmuError` if either is missing."""
    d = fmu_dir(directory)
    paths = (d / f"{CONTROLLER_ID}.fmu", d / f"{PLANT_ID}.fmu")
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise FmuError(
            "FMU(s) not found: " + ", ".join(missing) + ". Build them with "
            "`cargo run --release -p eha-packager` (writes target/fmu/), "
            "or point --fmu-dir / EHA_FMU_DIR at the folder that holds them."
        )
    return paths


def enumeration_items(md: ModelDescription, variable: str) -> dict[str, int]:
    """{item name: code} of an Enumeration variable, as its modelDescription declares them."""
    v = next((v for v in md.modelVariables if v.name == variable), None)
    if v is None:
        raise FmuError(f"{md.modelName}: no variable named {variable!r}")
    if v.type != "Enumeration" or v.declaredType is None:
        raise FmuError(f"{md.modelName}: {variable!r} is a {v.type}, not an Enumeration")
    return {item.name: int(item.value) for item in v.declaredType.items}


def enumeration_code(md: ModelDescription, variable: str, item: str | int) -> int:
    """The code of `item` (a name, or a code that is checked) of an Enumeration variable."""
    items = enumeration_items(md, variable)
    if isinstance(item, bool) or not isinstance(item, (str, int)):
        raise FmuError(f"{md.modelName}: {variable} takes one of {list(items)}, got {item!r}")
    if isinstance(item, int):
        if item not in items.values():
            raise FmuError(f"{md.modelName}: {variable} has no code {item}; codes {sorted(items.values())}")
        return item
    if item not in items:
        raise FmuError(f"{md.modelName}: {variable} has no item {item!r}; one of {list(items)}")
    return items[item]


# Prototypes with void* arguments so that raw buffer addresses can be passed.
_SET_GET_REAL = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t, c_void_p)
_DO_STEP = CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_int)
_SET_GET_FLOAT64 = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t, c_void_p, c_size_t)
_DO_STEP3 = CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_bool, c_void_p, c_void_p, c_void_p, c_void_p)

STATUS_NAMES = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]


def status_name(status: int) -> str:
    return STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else str(status)


@dataclass
class ExtractedFmu:
    """An FMU unpacked to a private folder, with its parsed modelDescription."""

    path: Path
    unzipdir: Path
    md: ModelDescription

    @classmethod
    def open(cls, path: Path, parent: Path | None = None) -> ExtractedFmu:
        """Unpack `path` into a fresh folder under `parent` (default: the system's temp folder);
        :meth:`close` removes it."""
        path = Path(path)
        unzipdir = Path(tempfile.mkdtemp(prefix=path.stem + "-", dir=parent))
        fmpy.extract(str(path), unzipdir=str(unzipdir))
        md = fmpy.read_model_description(str(unzipdir / "modelDescription.xml"))
        if md.coSimulation is None:
            raise FmuError(f"{path}: not a Co-Simulation FMU")
        return cls(path=path, unzipdir=unzipdir, md=md)

    def enumeration_items(self, variable: str) -> dict[str, int]:
        return enumeration_items(self.md, variable)

    def close(self) -> None:
        shutil.rmtree(self.unzipdir, ignore_errors=True)


class Slave:
    """One instance of an extracted FMU: fmpy for setup, raw ctypes calls for the hot loop.

    Life cycle: :meth:`instantiate` once, then per run :meth:`start` (setupExperiment,
    enterInitializationMode), :meth:`set_parameters`, :meth:`exit_initialization`, the stepping,
    and :meth:`reset` before the next run; :meth:`unload` at the end.
    """

    def __init__(self, fmu: ExtractedFmu, instance_name: str):
        self.fmu = fmu
        self.md = fmu.md
        self.messages: list[str] = []
        self.vars = {v.name: v for v in self.md.modelVariables}
        self._slave = fmi2.FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=str(fmu.unzipdir),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self._callbacks = fmi2.fmi2CallbackFunctions()
        self._callbacks.logger = fmi2.fmi2CallbackLoggerTYPE(self._log)
        self._callbacks.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self._callbacks.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmpy.free)
        # No fmpy.logging.addLoggerProxy: it keeps one logger per process, so with several instances
        # the messages would reach the last one made. These FMUs format their messages themselves and
        # pass no printf arguments (a literal '%' comes as '%%'), see _log.
        self._instantiated = False
        dll = self._slave.dll
        self.set_real = _SET_GET_REAL(("fmi2SetReal", dll))
        self.get_real = _SET_GET_REAL(("fmi2GetReal", dll))
        self.do_step = _DO_STEP(("fmi2DoStep", dll))
        self.component: int = 0

    def _log(self, env, instance, status, category, message) -> None:
        text = message.decode("utf-8", "replace").replace("%%", "%") if message else ""
        cat = category.decode("utf-8", "replace") if category else ""
        self.messages.append(f"[{status_name(status)}] {cat}: {text}")

    def error(self, what: str, status: int | None = None) -> FmuError:
        """An :class:`FmuError` naming the call, the status and the FMU's last messages."""
        st = "" if status is None else f" -> {status_name(status)}"
        tail = "\n  ".join(self.messages[-8:])
        return FmuError(f"{self.md.modelName}: {what}{st}" + (f"\n  {tail}" if tail else ""), status)

    def vr(self, name: str) -> int:
        """Value reference of variable `name`; :class:`FmuError` if the FMU has none."""
        v = self.vars.get(name)
        if v is None:
            raise self.error(f"no variable named {name!r}")
        return v.valueReference

    def has(self, name: str) -> bool:
        return name in self.vars

    def instantiate(self) -> None:
        try:
            self._slave.instantiate(callbacks=self._callbacks)
        except Exception as exc:  # noqa: BLE001 - rethrown with the FMU's log
            raise self.error(f"fmi2Instantiate failed ({exc})") from None
        self._instantiated = True
        self.component = self._slave.component

    def start(self, start_time: float, stop_time: float) -> None:
        """setupExperiment and enterInitializationMode (after instantiate or reset)."""
        try:
            self._slave.setupExperiment(startTime=start_time, stopTime=stop_time)
            self._slave.enterInitializationMode()
        except Exception as exc:  # noqa: BLE001 - rethrown with the FMU's log
            raise self.error(f"setupExperiment/enterInitializationMode failed ({exc})") from None

    def reset(self) -> None:
        """fmi2Reset: back to the state right after instantiation (legal also after an error)."""
        try:
            self._slave.reset()
        except Exception as exc:  # noqa: BLE001
            raise self.error(f"fmi2Reset failed ({exc})") from None
        self.messages.clear()

    def set_parameters(self, values: dict[str, float | int | str]) -> None:
        """Set parameters by name: an Enumeration by item name (or code), Integer through
        fmi2SetInteger, Real through fmi2SetReal, Boolean through fmi2SetBoolean."""
        for name, value in values.items():
            v = self.vars.get(name)
            if v is None:
                raise self.error(f"no variable named {name!r}")
            try:
                if v.type == "Enumeration":
                    self._slave.setInteger([v.valueReference], [enumeration_code(self.md, name, value)])
                elif v.type == "Integer":
                    self._slave.setInteger([v.valueReference], [int(value)])
                elif v.type == "Real":
                    self._slave.setReal([v.valueReference], [float(value)])
                elif v.type == "Boolean":
                    self._slave.setBoolean([v.valueReference], [bool(value)])
                else:
                    raise self.error(f"cannot set {name!r} of type {v.type}")
            except FmuError:
                raise
            except Exception as exc:  # noqa: BLE001
                raise self.error(f"setting {name} = {value!r} failed ({exc})") from None

    def get_reals(self, names: list[str]) -> list[float]:
        return self._slave.getReal([self.vr(n) for n in names])

    def exit_initialization(self) -> None:
        try:
            self._slave.exitInitializationMode()
        except Exception as exc:  # noqa: BLE001
            raise self.error(f"exitInitializationMode failed ({exc})") from None

    def terminate(self) -> None:
        """fmi2Terminate, ignoring a refusal (the instance may be in the error state)."""
        if self._instantiated:
            try:
                self._slave.terminate()
            except Exception:  # noqa: BLE001 - a reset or free follows
                pass

    def unload(self) -> None:
        """Free the instance and unload the library: exactly one dlclose per load, since fmpy's
        freeInstance already unloads (a second dlclose would unload the library under another
        instance of the same FMU in this process)."""
        if self._slave is None:
            return
        try:
            if self._instantiated:
                self._slave.freeInstance()
            else:
                self._slave.freeLibrary()
        except Exception:  # noqa: BLE001 - unloading is best effort
            pass
        finally:
            self._instantiated = False
            self._slave = None


class Slave3(Slave):
    """An instance of an FMI 3.0 Co-Simulation FMU behind :class:`Slave`'s interface, so that the
    one master (:class:`eha_validation.cosim.LoopPair`) drives either standard: fmpy's
    :class:`fmpy.fmi3.FMU3Slave` for setup, raw ctypes calls of fmi3SetFloat64, fmi3DoStep and
    fmi3GetFloat64 (adapted to the FMI 2.0 call shapes the master uses) for the hot loop.
    Enumerations are set with fmi3SetInt64, Integers with fmi3SetInt32."""

    def __init__(self, fmu: ExtractedFmu, instance_name: str):
        self.fmu = fmu
        self.md = fmu.md
        self.messages: list[str] = []
        self.vars = {v.name: v for v in self.md.modelVariables}
        self._slave = fmi3.FMU3Slave(
            guid=self.md.guid,
            unzipDirectory=str(fmu.unzipdir),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self._instantiated = False
        dll = self._slave.dll
        set3 = _SET_GET_FLOAT64(("fmi3SetFloat64", dll))
        get3 = _SET_GET_FLOAT64(("fmi3GetFloat64", dll))
        step3 = _DO_STEP3(("fmi3DoStep", dll))
        # fmi3DoStep's outputs: eventHandlingNeeded, terminateSimulation, earlyReturn (bool) and
        # lastSuccessfulTime (double), in buffers reused by every step.
        self.step_flags = (c_bool * 3)()
        self.last_successful_time = c_double()
        f = addressof(self.step_flags)
        pev, pterm, pearly, plast = f, f + 1, f + 2, addressof(self.last_successful_time)
        self.set_real = lambda c, vr, n, v: set3(c, vr, n, v, n)
        self.get_real = lambda c, vr, n, v: get3(c, vr, n, v, n)
        self.do_step = lambda c, t, h, ns: step3(c, t, h, ns, pev, pterm, pearly, plast)
        self.component: int = 0

    def _log(self, env, status, category, message) -> None:  # fmi3LogMessageCallback: not printf-like
        text = message.decode("utf-8", "replace") if message else ""
        cat = category.decode("utf-8", "replace") if category else ""
        self.messages.append(f"[{status_name(status)}] {cat}: {text}")

    def instantiate(self) -> None:
        try:
            self._slave.instantiate(logMessage=self._log)
        except Exception as exc:  # noqa: BLE001 - rethrown with the FMU's log
            raise self.error(f"fmi3InstantiateCoSimulation failed ({exc})") from None
        self._instantiated = True
        self.component = self._slave.component

    def start(self, start_time: float, stop_time: float) -> None:
        """fmi3EnterInitializationMode (after instantiate or reset)."""
        try:
            self._slave.enterInitializationMode(startTime=start_time, stopTime=stop_time)
        except Exception as exc:  # noqa: BLE001 - rethrown with the FMU's log
            raise self.error(f"fmi3EnterInitializationMode failed ({exc})") from None

    def set_parameters(self, values: dict[str, float | int | str]) -> None:
        for name, value in values.items():
            v = self.vars.get(name)
            if v is None:
                raise self.error(f"no variable named {name!r}")
            try:
                if v.type == "Enumeration":
                    self._slave.setInt64([v.valueReference], [enumeration_code(self.md, name, value)])
                elif v.type == "Int32":
                    self._slave.setInt32([v.valueReference], [int(value)])
                elif v.type == "Float64":
                    self._slave.setFloat64([v.valueReference], [float(value)])
                elif v.type == "Boolean":
                    self._slave.setBoolean([v.valueReference], [bool(value)])
                else:
                    raise self.error(f"cannot set {name!r} of type {v.type}")
            except FmuError:
                raise
            except Exception as exc:  # noqa: BLE001
                raise self.error(f"setting {name} = {value!r} failed ({exc})") from None

    def get_reals(self, names: list[str]) -> list[float]:
        return self._slave.getFloat64([self.vr(n) for n in names])


def slave(fmu: ExtractedFmu, instance_name: str) -> Slave:
    """A :class:`Slave` (FMI 2.0) or :class:`Slave3` (FMI 3.0), as the FMU's modelDescription
    says."""
    if fmu.md.fmiVersion.startswith("3"):
        return Slave3(fmu, instance_name)
    return Slave(fmu, instance_name)
