"""Shared helpers of the FMU tests (test_fmu_*.py): paths, the CLI trace, the
input signals, and log capture for fmpy's low-level FMU2Slave / FMU3Slave."""
import os
import shutil
import subprocess
import tempfile
from ctypes import byref
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
TARGET = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
FMU_DIR = TARGET / "fmu"
VERSIONS = ["fmi2", "fmi3"]


def fmu_models() -> list:
    """The packaged models, from `fmu-tool list` (the only list of them)."""
    exe = TARGET / "release" / "fmu-tool"
    r = subprocess.run([str(exe), "list"], check=True, capture_output=True, text=True)
    return r.stdout.split()


MODELS = fmu_models()


def fmu(version: str, model: str) -> str:
    p = FMU_DIR / version / f"{model}.fmu"
    assert p.exists(), f"{p} missing: run scripts/package-fmus.sh"
    return str(p)


def read_csv(path) -> np.ndarray:
    return np.genfromtxt(path, delimiter=",", names=True, dtype=float, deletechars="")


def cli_trace(scenario: str, out_dir: Path) -> np.ndarray:
    """`rotorsim simulate --scenario <scenario>`'s trace.csv."""
    exe = TARGET / "release" / "rotorsim"
    subprocess.run([str(exe), "simulate", "--scenario", scenario, "--out", str(out_dir)], check=True, capture_output=True)
    return read_csv(out_dir / "trace.csv")


def fmu_inputs(scenario: str, path: Path) -> np.ndarray:
    """The Quadrotor FMU's input signals for a scenario (`fmu-tool inputs`)."""
    exe = TARGET / "release" / "fmu-tool"
    subprocess.run([str(exe), "inputs", scenario, str(path)], check=True)
    return read_csv(path)


def vrs(model_description) -> dict:
    return {v.name: v.valueReference for v in model_description.modelVariables}


class Log:
    """Collects (status, category, message) of an instance's log calls."""

    def __init__(self):
        self.messages = []

    def text(self):
        return "\n".join(m for _, _, m in self.messages)

    def clear(self):
        self.messages.clear()

    def fmi2_callbacks(self):
        from fmpy.fmi2 import (fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE,
                               fmi2CallbackFreeMemoryTYPE, calloc, free)
        from fmpy.logging import addLoggerProxy

        def logger(env, name, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(cb))  # formats the variadic message
        self._keep = (cb, logger)
        return cb

    def fmi3_callback(self):
        def log_message(env, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))
        self._keep3 = log_message
        return log_message


class Slave:
    """An extracted FMU and a low-level fmpy slave instance with log capture."""

    def __init__(self, version: str, model: str, name: str = "inst", logging_on=False, unzip_dir=None):
        """`unzip_dir`: instantiate from an already extracted FMU (the same loaded
        library as other instances of that directory) instead of a fresh copy."""
        from fmpy import extract, read_model_description
        self.path = fmu(version, model)
        self.md = read_model_description(self.path)
        self.owns_dir = unzip_dir is None
        if unzip_dir is None:
            self.dir = tempfile.mkdtemp(prefix="rotorsim-fmu-")
            extract(self.path, self.dir)
        else:
            self.dir = str(unzip_dir)
        self.vr = vrs(self.md)
        self.version = version
        self.log = Log()
        if version == "fmi2":
            from fmpy.fmi2 import FMU2Slave
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                                 modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
            self.fmu.instantiate(callbacks=self.log.fmi2_callbacks(), loggingOn=logging_on)
        else:
            from fmpy.fmi3 import FMU3Slave
            self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=self.dir,
                                 modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
            self.fmu.instantiate(loggingOn=logging_on, logMessage=self.log.fmi3_callback())

    def init(self, start=0.0, stop=None):
        if self.version == "fmi2":
            self.fmu.setupExperiment(startTime=start, stopTime=stop)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=start, stopTime=stop)
        self.fmu.exitInitializationMode()

    def get(self, name):
        if self.version == "fmi2":
            return self.fmu.getReal([self.vr[name]])[0]
        return self.fmu.getFloat64([self.vr[name]])[0]

    def set(self, name, value):
        if self.version == "fmi2":
            return self.fmu.setReal([self.vr[name]], [value])
        return self.fmu.setFloat64([self.vr[name]], [value])

    def step(self, t, h):
        return self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def outputs(self):
        names = [v.name for v in self.md.modelVariables if v.causality == "output"]
        refs = [self.vr[n] for n in names]
        vals = self.fmu.getReal(refs) if self.version == "fmi2" else self.fmu.getFloat64(refs)
        return dict(zip(names, vals))

    def close(self):
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()
        if self.owns_dir:
            shutil.rmtree(self.dir, ignore_errors=True)
