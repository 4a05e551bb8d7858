"""Checks a qcar damper FMU in fmpy, an FMI implementation independent of qcar.

usage:
  python3 fmu_check.py validate FMU
      fmpy's validation of the FMU (the standard's XML schema and rules) and one run of
      fmpy.simulate_fmu (its own co-simulation driver) over the default experiment; prints
      {"problems": [...], "simulated": n_rows, "variables": [...]}
  python3 fmu_check.py rig FMU AMPLITUDE_M FREQUENCY_HZ CYCLES STEP_S
      the rig's sine stroke x = A sin(2 pi f t), v = dx/dt set at every communication point
      (STEP_S apart); prints {"t": [...], "F": [...], "p_min": [...]} at the points
  python3 fmu_check.py quarter-car FMU SCENARIO.resolved.json STEP_S
      a quarter car written here around the FMU on the scenario's cosine bump (the host
      integrates body and wheel with RK4, the FMU gives the damper force); prints the
      ISO 2631-1 Wk-weighted body acceleration RMS a_w and the dynamic tyre load RMS over the
      static load at the scenario's sample rate, and the series
  python3 fmu_check.py bad-parameter FMU NAME VALUE
      sets parameter NAME to VALUE before initialisation; prints {"status": ..., "log": [...]}
      with fmpy's status of the step that refused it and the FMU's log messages
  python3 fmu_check.py force FMU V [NAME=VALUE ...]
      the force at x = 0 and stroke velocity V with the parameters set before initialisation;
      prints {"F": ...}
  python3 fmu_check.py state FMU
      fmi2GetFMUstate / fmi2SetFMUstate and the serialised state: a step taken twice from the
      same saved state gives the same force; prints {"first": F, "again": F, "serialised": F}

Units SI; the FMU's conventions: x and v positive in rebound, F positive in rebound.
"""

import json
import math
import sys

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
)
from fmpy import calloc, free
from fmpy.validation import validate_fmu


class Damper:
    """One instance of the FMU, with the log messages it sent."""

    def __init__(self, path, start_values=None, name="damper", initialize=True):
        self.md = read_model_description(path)
        self.dir = extract(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.log = []

        def logger(env, instance, status, category, message):
            self.log.append(message.decode("utf-8", "replace"))

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(callbacks=self.callbacks)
        if initialize:
            self.initialize(start_values)

    def initialize(self, start_values=None):
        self.fmu.setupExperiment(startTime=0.0)
        for k, v in (start_values or {}).items():
            self.fmu.setReal([self.vr[k]], [v])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def force(self, x, v):
        """Sets the inputs and returns F [N] at the current communication point."""
        self.fmu.setReal([self.vr["x"], self.vr["v"]], [x, v])
        return self.fmu.getReal([self.vr["F"]])[0]

    def get(self, name):
        return self.fmu.getReal([self.vr[name]])[0]

    def step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def validate(path):
    problems = validate_fmu(path)
    md = read_model_description(path)
    result = simulate_fmu(path, stop_time=0.1, output_interval=1e-3, validate=True)
    print(
        json.dumps(
            {
                "problems": [str(p) for p in problems],
                "simulated": int(len(result)),
                "variables": [v.name for v in md.modelVariables],
                "model_identifier": md.coSimulation.modelIdentifier,
                "can_get_and_set_fmu_state": bool(md.coSimulation.canGetAndSetFMUstate),
            }
        )
    )


def rig(path, amplitude, frequency, cycles, h):
    d = Damper(path)
    w = 2 * math.pi * frequency
    n = int(round(cycles / frequency / h))
    ts, fs, pmin = [], [], []
    has_p = "p_min" in d.vr
    for k in range(n + 1):
        t = k * h
        f = d.force(amplitude * math.sin(w * t), amplitude * w * math.cos(w * t))
        ts.append(t)
        fs.append(f)
        pmin.append(d.get("p_min") if has_p else None)
        if k < n:
            d.step(t, h)
    d.close()
    print(json.dumps({"t": ts, "F": fs, "p_min": pmin}))


def wk_filter(rate):
    """ISO 2631-1 (1997) Annex A, Wk: band limiting (high pass f1, low pass f2, Butterworth
    Q = 1/sqrt 2), acceleration-velocity transition (f3, f4, Q4) and upward step (f5, Q5,
    f6, Q6), each analog section discretised by the bilinear transform pre-warped at its own
    corner. Returns the list of second-order sections (b, a)."""
    f1, f2, f3, f4, q4, f5, q5, f6, q6 = 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91
    q1 = q2 = 1 / math.sqrt(2)
    T = 1.0 / rate

    def warp(f):
        return 2 / T * math.tan(math.pi * f * T)

    def bilinear(num, den, fw):
        # analog num(s), den(s) of degree 2 as [c2, c1, c0]; s = K (1 - z^-1)/(1 + z^-1)
        # with K = w_a / tan(w_a T / 2) for the pre-warped frequency
        wa = 2 * math.pi * fw
        K = wa / math.tan(wa * T / 2)

        def poly(c):
            c2, c1, c0 = c
            return [
                c2 * K * K + c1 * K + c0,
                -2 * c2 * K * K + 2 * c0,
                c2 * K * K - c1 * K + c0,
            ]

        b, a = poly(num), poly(den)
        return [x / a[0] for x in b], [x / a[0] for x in a]

    w1, w2 = 2 * math.pi * f1, 2 * math.pi * f2
    w3, w4, w5, w6 = (2 * math.pi * f for f in (f3, f4, f5, f6))
    sections = [
        # high pass: s^2 / (s^2 + w1/Q1 s + w1^2)
        bilinear([1, 0, 0], [1, w1 / q1, w1 * w1], f1),
        # low pass: w2^2 / (s^2 + w2/Q2 s + w2^2)
        bilinear([0, 0, w2 * w2], [1, w2 / q2, w2 * w2], f2),
        # a-v transition: (s + w3) / w3 / ((s^2 + w4/Q4 s + w4^2) / w4^2)
        bilinear([0, w4 * w4 / w3, w4 * w4], [1, w4 / q4, w4 * w4], f4),
        # upward step: (w5/w6)^2 (1 + s/(Q5 w5) + s^2/w5^2) / (1 + s/(Q6 w6) + s^2/w6^2)
        #            = (s^2 + w5/Q5 s + w5^2) / (s^2 + w6/Q6 s + w6^2)
        bilinear([1, w5 / q5, w5 * w5], [1, w6 / q6, w6 * w6], f6),
    ]
    return sections


def sos_filter(sections, x):
    y = np.asarray(x, dtype=float)
    for b, a in sections:
        out = np.zeros_like(y)
        x1 = x2 = y1 = y2 = 0.0
        for i, xi in enumerate(y):
            yi = b[0] * xi + b[1] * x1 + b[2] * x2 - a[1] * y1 - a[2] * y2
            x2, x1, y2, y1 = x1, xi, y1, yi
            out[i] = yi
        y = out
    return y


def quarter_car(path, scenario_path, h):
    with open(scenario_path, encoding="utf-8") as f:
        sc = json.load(f)
    p = sc["vehicle"]
    road = sc["road"]
    assert road["type"] == "cosine_bump", road
    speed, duration, rate = sc["speed_m_s"], sc["duration_s"], sc["sample_rate_hz"]
    ms, mu = p["sprung_mass_kg"], p["unsprung_mass_kg"]
    ks, kt, ct = p["spring_rate_n_m"], p["tyre_stiffness_n_m"], p["tyre_damping_n_s_m"]
    mr, x_static, g = p["motion_ratio"], p["damper_static_stroke_m"], p["gravity_m_s2"]
    bump, rebound = p["bump_stop"], p["rebound_stop"]
    height, length, start = road["height_m"], road["length_m"], road["position_m"]
    load = (ms + mu) * g  # static tyre load [N]
    deflection0 = load / kt  # static tyre deflection [m]

    def road_at(t):
        """Road height [m] and its rate [m/s] under the tyre at time t."""
        s = speed * t - start
        if 0.0 <= s <= length:
            k = 2 * math.pi / length
            return 0.5 * height * (1 - math.cos(k * s)), 0.5 * height * k * speed * math.sin(k * s)
        return 0.0, 0.0

    def stop(st, travel):
        d = travel - st["clearance_m"]
        return st["k_lin_n_m"] * d + st["k_cubic_n_m3"] * d**3 if d > 0 else 0.0

    def tyre_dyn(t, zu, vu):
        zr, vr = road_at(t)
        dd = zr - zu
        f = kt * dd + ct * (vr - vu)
        contact = deflection0 + dd > 0 and load + f > 0
        return f if contact else -load

    def accel(t, y, f_damper):
        zs, vs, zu, vu = y
        travel = zs - zu
        susp = -ks * travel + stop(bump, -travel) - stop(rebound, travel) - mr * f_damper
        return np.array([vs, susp / ms, vu, (tyre_dyn(t, zu, vu) - susp) / mu])

    d = Damper(path, name="quarter_car_damper")
    y = np.zeros(4)  # body z, body v, wheel z, wheel v from static equilibrium
    n = int(round(duration / h))
    every = int(round(1.0 / rate / h))
    f_prev = None
    t_out, a_body, tyre = [], [], []
    for k in range(n + 1):
        t = k * h
        x = x_static + mr * (y[0] - y[2])
        v = mr * (y[1] - y[3])
        f = d.force(x, v)
        if k % every == 0:
            t_out.append(t)
            a_body.append(accel(t, y, f)[1])
            tyre.append(tyre_dyn(t, y[2], y[3]))
        if k == n:
            break
        # the damper force over the step: extrapolated linearly from the last two points
        slope = 0.0 if f_prev is None else (f - f_prev) / h
        f_prev = f

        def fd(tau):
            return f + slope * tau

        k1 = accel(t, y, fd(0))
        k2 = accel(t + h / 2, y + h / 2 * k1, fd(h / 2))
        k3 = accel(t + h / 2, y + h / 2 * k2, fd(h / 2))
        k4 = accel(t + h, y + h * k3, fd(h))
        d.step(t, h)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    d.close()
    aw = sos_filter(wk_filter(rate), a_body)
    a_w = float(np.sqrt(np.mean(aw**2)))
    tyre_rms = float(np.sqrt(np.mean(np.asarray(tyre) ** 2)) / load)
    print(
        json.dumps(
            {
                "accel_wk_rms_m_s2": a_w,
                "tyre_load_rms_ratio": tyre_rms,
                "t": t_out,
                "body_a_m_s2": [float(a) for a in a_body],
            }
        )
    )


def bad_parameter(path, name, value):
    md = read_model_description(path)
    d = Damper(path, initialize=False)
    try:
        d.initialize({name: value})
        status = "accepted"
        d.fmu.terminate()
    except Exception as e:  # fmpy raises on a status of fmi2Error
        status = f"refused: {e}"
    d.fmu.freeInstance()
    print(json.dumps({"status": status, "log": d.log, "model": md.modelName}))


def state(path):
    d = Damper(path)
    h, w, a = 1e-3, 4 * math.pi, 0.05
    for k in range(100):
        t = k * h
        d.force(a * math.sin(w * t), a * w * math.cos(w * t))
        d.step(t, h)
    saved = d.fmu.getFMUstate()
    serial = d.fmu.serializeFMUstate(saved)
    t = 100 * h

    def one_step():
        d.force(a * math.sin(w * t), a * w * math.cos(w * t))
        d.step(t, h)
        return d.get("F")

    first = one_step()
    d.fmu.setFMUstate(saved)
    again = one_step()
    restored = d.fmu.deSerializeFMUstate(serial)
    d.fmu.setFMUstate(restored)
    serialised = one_step()
    d.fmu.freeFMUstate(saved)
    d.fmu.freeFMUstate(restored)
    d.close()
    print(json.dumps({"first": first, "again": again, "serialised": serialised}))


def force(path, v, sets):
    d = Damper(path, start_values={k: float(x) for k, x in (a.split("=") for a in sets)})
    f = d.force(0.0, v)
    d.close()
    print(json.dumps({"F": f}))


def main():
    cmd, path = sys.argv[1], sys.argv[2]
    if cmd == "validate":
        validate(path)
    elif cmd == "rig":
        amplitude, frequency, cycles, h = map(float, sys.argv[3:7])
        rig(path, amplitude, frequency, cycles, h)
    elif cmd == "quarter-car":
        quarter_car(path, sys.argv[3], float(sys.argv[4]))
    elif cmd == "bad-parameter":
        bad_parameter(path, sys.argv[3], float(sys.argv[4]))
    elif cmd == "force":
        force(path, float(sys.argv[3]), sys.argv[4:])
    elif cmd == "state":
        state(path)
    else:
        sys.exit(f"unknown command {cmd}")


if __name__ == "__main__":
    main()
