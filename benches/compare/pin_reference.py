"""Pinocchio's values for brunovsky's checks and its timings for `cargo xtask bench-compare --robots`.

Usage: python pin_reference.py REQUEST.json > REPLY.json

REQUEST: {"mode": "values" | "timing",
          "models": [{"name": ..., "urdf": PATH, "armature": [..] (optional),
                      "gravity": [gx, gy, gz],
                      "states": [{"q": [..], "qd": [..], "qdd": [..], "tau": [..]}, ...]}],
          "rounds": 7 (timing only), "reps": 200 (timing only)}

values: per model and state, Pinocchio 4's buildModelFromUrdf of the same file (fixed base,
fixed joints merged as Pinocchio merges them), then
  M = crba (upper triangle mirrored), C = computeCoriolisMatrix, G = computeGeneralizedGravity,
  Cqd = C qd, tau = rnea, qdd = aba, and the placement oMi of the last joint (R row-major, p).
timing: per model and kernel, the best of `rounds` loops of `reps` passes over the states, in
seconds per call, timed from Python with time.perf_counter (so each call carries the Python to
C++ binding overhead of pinocchio's Python API).
"""

import json
import sys
import time

import numpy as np
import pinocchio as pin


def build(spec):
    model = pin.buildModelFromUrdf(spec["urdf"])
    model.gravity.linear = np.array(spec["gravity"], dtype=float)
    arm = spec.get("armature")
    if arm is not None:
        model.armature = np.array(arm, dtype=float)
    return model, model.createData()


def values(spec):
    model, data = build(spec)
    out = []
    for st in spec["states"]:
        q, qd, qdd, tau = (np.array(st[k], dtype=float) for k in ("q", "qd", "qdd", "tau"))
        m = pin.crba(model, data, q).copy()
        m = np.triu(m) + np.triu(m, 1).T
        c = pin.computeCoriolisMatrix(model, data, q, qd).copy()
        g = pin.computeGeneralizedGravity(model, data, q).copy()
        t = pin.rnea(model, data, q, qd, qdd).copy()
        a = pin.aba(model, data, q, qd, tau).copy()
        pin.forwardKinematics(model, data, q)
        last = data.oMi[model.njoints - 1]
        out.append(
            {
                "m": m.tolist(),
                "c": c.tolist(),
                "g": g.tolist(),
                "cqd": (c @ qd).tolist(),
                "tau": t.tolist(),
                "qdd": a.tolist(),
                "r": last.rotation.tolist(),
                "p": last.translation.tolist(),
            }
        )
    return {"name": spec["name"], "nq": model.nq, "states": out}


def timing(spec, rounds, reps):
    model, data = build(spec)
    states = [
        tuple(np.array(st[k], dtype=float) for k in ("q", "qd", "qdd", "tau")) for st in spec["states"]
    ]
    kernels = {
        "id": lambda q, qd, qdd, tau: pin.rnea(model, data, q, qd, qdd),
        "m": lambda q, qd, qdd, tau: pin.crba(model, data, q),
        "c": lambda q, qd, qdd, tau: pin.computeCoriolisMatrix(model, data, q, qd),
        "g": lambda q, qd, qdd, tau: pin.computeGeneralizedGravity(model, data, q),
        "mcg": lambda q, qd, qdd, tau: (
            pin.crba(model, data, q),
            pin.computeCoriolisMatrix(model, data, q, qd),
            pin.computeGeneralizedGravity(model, data, q),
        ),
        "fd": lambda q, qd, qdd, tau: pin.aba(model, data, q, qd, tau),
    }
    out = {}
    for name, f in kernels.items():
        best = float("inf")
        for _ in range(rounds):
            t0 = time.perf_counter()
            for _ in range(reps):
                for q, qd, qdd, tau in states:
                    f(q, qd, qdd, tau)
            best = min(best, (time.perf_counter() - t0) / (reps * len(states)))
        out[name] = best
    # the cost of a Python call that does nothing, for the reader to judge the binding overhead
    best = float("inf")
    noop = lambda q, qd, qdd, tau: None  # noqa: E731
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(reps):
            for q, qd, qdd, tau in states:
                noop(q, qd, qdd, tau)
        best = min(best, (time.perf_counter() - t0) / (reps * len(states)))
    out["python_call"] = best
    return {"name": spec["name"], "nq": model.nq, "seconds": out}


def main():
    req = json.load(open(sys.argv[1]))
    if req["mode"] == "values":
        reply = [values(s) for s in req["models"]]
    else:
        reply = [timing(s, req.get("rounds", 7), req.get("reps", 200)) for s in req["models"]]
    json.dump({"pinocchio": pin.__version__, "models": reply}, sys.stdout)


if __name__ == "__main__":
    main()
