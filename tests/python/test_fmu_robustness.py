"""Robustness of the FMI glue through fmpy's low-level FMU2Slave / FMU3Slave:
each case asserts the status, the message logged through the callback (logging
is off: errors are always logged) and that the instance (and the host process)
lives on."""
import math
import os

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from fmu_helpers import VERSIONS, Slave, fmu

ERROR, DISCARD = 3, 2


@pytest.fixture(params=VERSIONS)
def q(request):
    s = Slave(request.param, "Quadrotor")
    yield s
    s.close()


def expect_error(s, fn, *args, status=ERROR, text=""):
    s.log.clear()
    with pytest.raises(FMICallException) as e:
        fn(*args)
    assert e.value.status == status
    assert text in s.log.text(), s.log.messages
    assert any(st == status for st, _, _ in s.log.messages)


def steps(s, t0, n, h=1e-3):
    for k in range(n):
        s.step(t0 + k * h, h)
    return t0 + n * h


def test_nan_input_is_an_error(q):
    q.init()
    expect_error(q, q.set, "z_ref", math.nan, text="must be finite")
    expect_error(q, q.set, "d_x", math.inf, text="must be finite")
    q.set("z_ref", 1.0)
    steps(q, 0.0, 10)
    assert math.isfinite(q.get("z"))


def test_invalid_value_reference(q):
    q.init()
    get = q.fmu.getReal if q.version == "fmi2" else q.fmu.getFloat64
    expect_error(q, get, [99999], text="invalid value reference 99999")
    # a Real accessed as Integer
    get_int = q.fmu.getInteger if q.version == "fmi2" else q.fmu.getInt32
    expect_error(q, get_int, [q.vr["z"]], text="not an Integer")
    assert math.isfinite(q.get("z"))


def test_calls_out_of_order(q):
    expect_error(q, q.step, 0.0, 1e-3, text="illegal call sequence")
    expect_error(q, q.fmu.exitInitializationMode, text="illegal call sequence")
    q.init()
    if q.version == "fmi2":
        expect_error(q, q.fmu.setupExperiment, text="illegal call sequence")
        expect_error(q, q.fmu.enterInitializationMode, text="illegal call sequence")
    else:
        expect_error(q, q.fmu.enterInitializationMode, text="illegal call sequence")
    # a fixed parameter cannot change in step mode; a tunable one can
    expect_error(q, q.set, "control_dt", 2e-3, text="cannot be set in Step mode")
    q.set("mass", 0.5)
    steps(q, 0.0, 5)
    q.fmu.terminate()
    expect_error(q, q.step, 5e-3, 1e-3, text="illegal call sequence")
    q.fmu.reset()
    q.init()
    steps(q, 0.0, 5)


def test_do_step_size_and_time_checks(q):
    q.init(stop=1.0)
    expect_error(q, q.step, 0.0, 0.0, text="must be > 0")
    expect_error(q, q.step, 0.0, -1e-3, text="must be > 0")
    expect_error(q, q.step, 0.5, 1e-3, text="currentCommunicationPoint = 0.5 but the FMU is at t = 0")
    expect_error(q, q.step, 0.0, math.inf, text="must be > 0")
    expect_error(q, q.step, 0.0, 2.0, text="beyond the stop time")
    t = steps(q, 0.0, 3)
    expect_error(q, q.step, 0.0, 1e-3, text="but the FMU is at t = 0.003")
    q.step(t, 1e-3)


def test_parameter_out_of_range(q):
    expect_error(q, q.set, "mass", -1.0, text="out of range")
    expect_error(q, q.set, "dual_nn_smc.eps_x", 0.0, text="out of range")
    seti = q.fmu.setInteger if q.version == "fmi2" else q.fmu.setInt32
    expect_error(q, seti, [q.vr["controller"]], [99], text="out of range")
    q.set("mass", 0.5)
    q.init()
    expect_error(q, q.set, "mass", 1e9, text="out of range")
    steps(q, 0.0, 5)
    assert q.get("mass") == 0.5


def test_crash_terminates_the_simulation(q):
    # 5 m up, rotors limited to 1 rad/s: free fall, impact at ~9.9 m/s
    q.set("z_0", 5.0)
    q.set("omega_max", 1.0)
    q.init()
    t, h = 0.0, 1e-3
    if q.version == "fmi2":
        from fmpy.fmi2 import fmi2Terminated, fmi2LastSuccessfulTime
        with pytest.raises(FMICallException) as e:
            for _ in range(5000):
                q.step(t, h)
                t += h
        assert e.value.status == DISCARD
        assert q.fmu.getBooleanStatus(fmi2Terminated) == 1
        last = q.fmu.getRealStatus(fmi2LastSuccessfulTime)
    else:
        for _ in range(5000):
            _, terminate, _, last = q.step(t, h)
            if terminate:
                break
            t += h
        assert terminate
    assert "ground impact" in q.log.text()
    assert abs(last - math.sqrt(2 * 5.0 / 9.81)) < 0.01, last
    assert q.get("z") <= 1e-9
    expect_error(q, q.step, t + h, h, text="the model terminated")


def get_state(s):
    return s.fmu.getFMUstate() if s.version == "fmi2" else s.fmu.getFMUState()


def set_state(s, st):
    return s.fmu.setFMUstate(st) if s.version == "fmi2" else s.fmu.setFMUState(st)


def serialize(s, st):
    return s.fmu.serializeFMUstate(st) if s.version == "fmi2" else s.fmu.serializeFMUState(st)


def deserialize(s, b):
    return s.fmu.deSerializeFMUstate(b) if s.version == "fmi2" else s.fmu.deserializeFMUState(b)


def outputs_bits(s):
    return np.array(list(s.outputs().values()), dtype=np.float64).view(np.uint64)


def test_fmu_state_replays_bit_identically(q):
    q.set("x_ref", 0.3)
    q.set("d_x", 0.4)
    q.init()
    t = steps(q, 0.0, 1500)
    st = get_state(q)
    data = serialize(q, st)
    t_end = steps(q, t, 700)
    a = outputs_bits(q)
    set_state(q, st)
    assert steps(q, t, 700) == t_end
    b = outputs_bits(q)
    assert np.array_equal(a, b)
    # serialized, deserialized, restored into a second instance
    other = Slave(q.version, "Quadrotor", name="other")
    try:
        st2 = deserialize(other, data)
        set_state(other, st2)
        steps(other, t, 700)
        assert np.array_equal(a, outputs_bits(other))
    finally:
        other.close()


def test_two_instances_are_independent():
    """Three instances, each from its own extracted copy of the archive (so three
    loaded libraries; one library shared by instances: the test below)."""
    for version in VERSIONS:
        a, b, alone = (Slave(version, "Quadrotor", name=n) for n in ("a", "b", "alone"))
        try:
            a.set("z_ref", 1.0)
            b.set("z_ref", 2.0)
            b.set("mass", 0.6)
            alone.set("z_ref", 2.0)
            alone.set("mass", 0.6)
            for s in (a, b, alone):
                s.init()
            for k in range(2000):
                a.step(k * 1e-3, 1e-3)
                b.step(k * 1e-3, 1e-3)
            steps(alone, 0.0, 2000)
            assert np.array_equal(outputs_bits(b), outputs_bits(alone))
            assert abs(a.get("z") - b.get("z")) > 0.01
        finally:
            for s in (a, b, alone):
                s.close()


def loaded_copies(path):
    """How many times the shared library at `path` is mapped into this process."""
    real = os.path.realpath(path)
    with open("/proc/self/maps") as f:
        return len({line.split()[-1] for line in f if line.rstrip().endswith(real)})


@pytest.mark.parametrize("version", VERSIONS)
def test_two_instances_in_one_loaded_library(version, tmp_path):
    """How libcosim and ecos use an FMU: one extracted directory, one dlopen'ed
    library, several instances. Each must carry its own state (no globals)."""
    from fmpy import extract
    d = tmp_path / "shared"
    extract(fmu(version, "Quadrotor"), str(d))
    a = Slave(version, "Quadrotor", name="a", unzip_dir=d)
    b = Slave(version, "Quadrotor", name="b", unzip_dir=d)
    alone = Slave(version, "Quadrotor", name="alone")  # its own copy, for reference
    alone_a = Slave(version, "Quadrotor", name="alone_a")
    try:
        lib = a.fmu.dll._name
        assert b.fmu.dll._name == lib and a.fmu.dll._handle == b.fmu.dll._handle, "one library"
        assert loaded_copies(lib) == 1
        a.set("z_ref", 1.0)
        b.set("z_ref", 2.0)
        b.set("mass", 0.6)
        alone.set("z_ref", 2.0)
        alone.set("mass", 0.6)
        alone_a.set("z_ref", 1.0)
        for s in (a, b, alone, alone_a):
            s.init()
        # interleaved steps through the one library
        for k in range(2000):
            a.step(k * 1e-3, 1e-3)
            b.step(k * 1e-3, 1e-3)
        steps(alone, 0.0, 2000)
        steps(alone_a, 0.0, 2000)
        # each equals the same run made alone, bit for bit, and they differ
        assert np.array_equal(outputs_bits(b), outputs_bits(alone))
        assert np.array_equal(outputs_bits(a), outputs_bits(alone_a))
        assert abs(a.get("z") - b.get("z")) > 0.01
        # freeing one instance leaves the other running
        a.close()
        a = None
        steps(b, 2.0, 100)
        steps(alone, 2.0, 100)
        assert np.array_equal(outputs_bits(b), outputs_bits(alone))
    finally:
        for s in (a, b, alone, alone_a):
            if s is not None:
                s.close()


def test_wrong_guid_is_refused(tmp_path):
    from fmpy.fmi2 import FMU2Slave
    s = Slave("fmi2", "Quadrotor")
    s.close()
    from fmu_helpers import Log
    from fmpy import extract
    d = str(tmp_path)
    extract(s.path, d)
    log = Log()
    f = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=d, modelIdentifier="Quadrotor")
    # fmpy raises a plain Exception when fmi2Instantiate returns NULL
    with pytest.raises(Exception, match="Failed to instantiate model") as e:
        f.instantiate(callbacks=log.fmi2_callbacks())
    assert e.type is Exception
    assert "matches none of this binary's models" in log.text()


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", ["Quadrotor", "QuadrotorPlant"])
def test_a_plant_its_rotors_cannot_lift_is_a_warning(version, model):
    """Parameters that leave four rotors at omega_max below the weight are taken:
    initialisation ends with the warning status and says why, and the FMU steps."""
    s = Slave(version, model, logging_on=True)
    try:
        s.set("mass", 100.0)
        if version == "fmi2":
            s.fmu.setupExperiment(startTime=0.0)
            s.fmu.enterInitializationMode()
            assert s.fmu.exitInitializationMode() == 1  # fmi2Warning
        else:
            s.fmu.enterInitializationMode(startTime=0.0)
            assert s.fmu.fmi3ExitInitializationMode(s.fmu.component) == 1  # fmi3Warning
        warned = [(st, c, m) for st, c, m in s.log.messages if "cannot hover" in m]
        assert warned, s.log.messages
        assert all(st == 1 and c == "logStatusWarning" for st, c, _ in warned), warned
        assert "above omega_max = 400 rad/s" in warned[0][2]
        steps(s, 0.0, 5)
    finally:
        s.close()
    # a plant that can hover initialises with the OK status and no such message
    s = Slave(version, model, logging_on=True)
    try:
        s.init()
        assert not any("cannot hover" in m for _, _, m in s.log.messages)
    finally:
        s.close()


def raw_step(s, t, h):
    """doStep's status (fmpy's wrappers return it only for FMI 2.0)."""
    from ctypes import byref
    if s.version == "fmi2":
        return s.fmu.fmi2DoStep(s.fmu.component, t, h, 1)
    from fmpy.fmi3 import fmi3Boolean, fmi3Float64
    flags = [fmi3Boolean() for _ in range(3)]
    last = fmi3Float64()
    return s.fmu.fmi3DoStep(s.fmu.component, t, h, fmi3Boolean(True),
                            *[byref(f) for f in flags], byref(last))


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", ["Quadrotor", "QuadrotorPlant"])
def test_an_input_that_leaves_the_plant_unliftable_warns_once(version, model):
    """A mass_scale driven mid-run to a plant the rotors cannot lift: the step
    that takes it returns the warning status and logs why, once; the steps after
    it are OK; lifting it again and dropping it again warns again."""
    s = Slave(version, model, logging_on=True)
    try:
        s.init()
        h, t = 1e-3, 0.0
        for _ in range(3):
            assert raw_step(s, t, h) == 0
            t += h
        s.log.clear()
        s.set("mass_scale", 20.0)  # 20 x 0.486 kg needs 894 rad/s; omega_max is 400
        assert raw_step(s, t, h) == 1  # Warning
        t += h
        warned = [(st, c, m) for st, c, m in s.log.messages if "cannot hover" in m]
        assert len(warned) == 1, s.log.messages
        assert warned[0][0] == 1 and warned[0][1] == "logStatusWarning", warned
        assert "DoStep to t = 0.004" in warned[0][2], warned  # the step that took it
        s.log.clear()
        for _ in range(3):
            assert raw_step(s, t, h) == 0
            t += h
        assert not any("cannot hover" in m for _, _, m in s.log.messages), s.log.messages
        s.set("mass_scale", 1.0)
        assert raw_step(s, t, h) == 0
        t += h
        s.set("mass_scale", 20.0)
        assert raw_step(s, t, h) == 1
    finally:
        s.close()
