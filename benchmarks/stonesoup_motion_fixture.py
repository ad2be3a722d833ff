"""Stone Soup's F(dt), Q(dt) (and ConstantTurn's f) for the motion models of
:mod:`tracker.filters.motion`, stored as the fixture tests/data/stonesoup_motion.json that
tests/test_motion_models.py compares our models with.

Run once, from the repository's root, with a Python that has ``stonesoup==1.9.1`` (and numpy,
scipy) installed; it does not import ``tracker``::

    /work/benchvenv/bin/python benchmarks/stonesoup_motion_fixture.py

(writes tests/data/stonesoup_motion.json; ``--check`` compares instead of writing). The test
imports :func:`compute` from here to recompute the values live where stonesoup is importable.

Every case is a spec that both sides read: Stone Soup's model here (:func:`stonesoup_model`),
ours in the test. Stone Soup orders a state by axis (``[x, vx, y, vy]``), we by derivative
(``[x, y, vx, vy]``); each case stores Stone Soup's entry names, so the test permutes by name.

The parameters are chosen where Stone Soup's own arithmetic keeps its digits (its Singer F and Q
and its KnownTurnRate F cancel catastrophically for small alpha dt and omega dt: with
alpha dt = 0.005 its Singer Q is off by 1e-11 relative): alpha dt >= 0.1, the
Ornstein-Uhlenbeck k dt >= 0.05 and |omega dt| >= 0.05 for every dt below, so that the
comparison to 1e-12 relative compares the models, not Stone Soup's rounding. Small alpha dt,
k dt and omega dt are tested against high-precision references in the tests instead.
"""

from __future__ import annotations

import datetime
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

#: The fixture this script writes.
FIXTURE = Path(__file__).resolve().parent.parent / "tests" / "data" / "stonesoup_motion.json"

#: The time steps of every case [s].
DTS = (0.1, 1.0, 7.3)

#: States ``[x, vx, y, vy, omega]`` (Stone Soup's order) at which ConstantTurn's f is stored.
CT_STATES = (
    (10.0, 3.0, -5.0, 1.0, 0.2),
    (-200.0, -12.5, 40.0, 7.0, -0.9),
    (0.0, 250.0, 0.0, -30.0, 0.04),
)

#: The cases: a name and a spec (``kind`` and our parameters; ``blocks`` for a combination).
CASES: tuple[dict[str, Any], ...] = (
    {"name": "cv_x", "kind": "cv", "q": 0.7, "axes": "x"},
    {"name": "cv_xy", "kind": "cv", "q": 0.3, "axes": "xy"},
    {"name": "cv_xyz", "kind": "cv", "q": 2.5, "axes": "xyz"},
    {"name": "ca_x", "kind": "ca", "q": 0.4, "axes": "x"},
    {"name": "ca_xy", "kind": "ca", "q": 1.3, "axes": "xy"},
    {"name": "ca_xyz", "kind": "ca", "q": 0.05, "axes": "xyz"},
    {"name": "singer_x", "kind": "singer", "alpha": 1.0, "q": 0.8, "axes": "x"},
    {"name": "singer_xy", "kind": "singer", "alpha": 2.5, "q": 3.0, "axes": "xy"},
    {"name": "singer_xyz", "kind": "singer", "alpha": 1.5, "q": 0.2, "axes": "xyz"},
    {"name": "ou_x", "kind": "ou", "k": 0.5, "q": 0.9, "axes": "x"},
    {"name": "ou_xy", "kind": "ou", "k": 2.0, "q": 1.7, "axes": "xy"},
    {"name": "ou_xyz", "kind": "ou", "k": 1.2, "q": 0.3, "axes": "xyz"},
    {"name": "ktr_ccw", "kind": "ktr", "omega": 0.6, "q": [0.5, 0.5]},
    {"name": "ktr_cw", "kind": "ktr", "omega": -1.1, "q": [0.2, 1.7]},
    {"name": "ct", "kind": "ct", "q": [0.5, 0.9], "q_omega": 0.01},
    {
        "name": "combined_cv_x_cv_y",
        "kind": "combined",
        "blocks": [
            {"kind": "cv", "q": 1.0, "axes": "x"},
            {"kind": "cv", "q": 0.25, "axes": "y"},
        ],
    },
    {
        "name": "combined_ktr_cv_z",
        "kind": "combined",
        "blocks": [
            {"kind": "ktr", "omega": 0.6, "q": [0.5, 0.5]},
            {"kind": "cv", "q": 0.1, "axes": "z"},
        ],
    },
    {
        "name": "combined_ct_cv_z",
        "kind": "combined",
        "blocks": [
            {"kind": "ct", "q": [0.5, 0.9], "q_omega": 0.01},
            {"kind": "cv", "q": 0.1, "axes": "z"},
        ],
    },
)


def stonesoup_model(spec: dict[str, Any]) -> tuple[Any, list[str], bool]:
    """Stone Soup's model of ``spec``, its entry names in its order, whether it is linear."""
    from stonesoup.models.transition import linear as ssl
    from stonesoup.models.transition.base import CombinedGaussianTransitionModel
    from stonesoup.models.transition.nonlinear import ConstantTurn

    kind = spec["kind"]
    if kind in ("cv", "ca", "singer", "ou"):
        models, names = [], []
        for a in spec["axes"]:
            if kind == "cv":
                models.append(ssl.ConstantVelocity(noise_diff_coeff=spec["q"]))
                names += [a, "v" + a]
            elif kind == "ca":
                models.append(ssl.ConstantAcceleration(noise_diff_coeff=spec["q"]))
                names += [a, "v" + a, "a" + a]
            elif kind == "ou":
                models.append(
                    ssl.OrnsteinUhlenbeck(noise_diff_coeff=spec["q"], damping_coeff=spec["k"])
                )
                names += [a, "v" + a]
            else:
                models.append(ssl.Singer(damping_coeff=spec["alpha"], noise_diff_coeff=spec["q"]))
                names += [a, "v" + a, "a" + a]
        return ssl.CombinedLinearGaussianTransitionModel(models), names, True
    if kind == "ktr":
        model = ssl.KnownTurnRate(
            turn_noise_diff_coeffs=np.array(spec["q"], dtype=float), turn_rate=spec["omega"]
        )
        return model, ["x", "vx", "y", "vy"], True
    if kind == "ct":
        model = ConstantTurn(
            linear_noise_coeffs=np.array(spec["q"], dtype=float),
            turn_noise_coeff=spec["q_omega"],
        )
        return model, ["x", "vx", "y", "vy", "omega"], False
    if kind == "combined":
        parts = [stonesoup_model(b) for b in spec["blocks"]]
        names = [n for _, ns, _ in parts for n in ns]
        linear = all(lin for _, _, lin in parts)
        cls = (
            ssl.CombinedLinearGaussianTransitionModel if linear else CombinedGaussianTransitionModel
        )
        return cls([m for m, _, _ in parts]), names, linear
    raise ValueError(f"unknown kind {kind!r}")


def _ct_states(names: list[str]) -> np.ndarray | None:
    """CT_STATES in the order ``names`` (other entries: z = 100 + i, vz = -2 + i), or None for
    a model without a turn rate."""
    if "omega" not in names:
        return None
    ct = ["x", "vx", "y", "vy", "omega"]
    rows = []
    for i, s in enumerate(CT_STATES):
        value = dict(zip(ct, s, strict=True))
        rows.append([value.get(n, {"z": 100.0 + i, "vz": -2.0 + i}.get(n, 0.0)) for n in names])
    return np.array(rows)


def compute(spec: dict[str, Any]) -> dict[str, Any]:
    """Stone Soup's F, Q (and f at :data:`CT_STATES` for a model with a turn rate) of ``spec``
    at every dt of :data:`DTS`, as lists (Stone Soup's order, ``names``)."""
    from stonesoup.types.state import State, StateVectors

    model, names, linear = stonesoup_model(spec)
    out: dict[str, Any] = {"names": names, "linear": linear, "dt": []}
    states = _ct_states(names)
    for dt in DTS:
        td = datetime.timedelta(seconds=dt)
        entry: dict[str, Any] = {
            "dt": dt,
            "F": np.asarray(model.matrix(time_interval=td)).tolist() if linear else None,
            "Q": np.asarray(model.covar(time_interval=td)).tolist(),
        }
        if states is not None:
            sv = State(StateVectors(states.T.copy()))
            entry["x"] = states.tolist()
            entry["f"] = np.asarray(model.function(sv, time_interval=td)).T.tolist()
        out["dt"].append(entry)
    return out


def build() -> dict[str, Any]:
    """The whole fixture."""
    import stonesoup

    return {
        "stonesoup_version": stonesoup.__version__,
        "command": "python benchmarks/stonesoup_motion_fixture.py",
        "cases": [{"name": c["name"], "spec": c, **compute(c)} for c in CASES],
    }


def main(argv: list[str]) -> int:
    fixture = build()
    if "--check" in argv:
        stored = json.loads(FIXTURE.read_text())
        same = json.dumps(stored, sort_keys=True) == json.dumps(fixture, sort_keys=True)
        print("fixture is up to date" if same else "fixture differs from a fresh computation")
        return 0 if same else 1
    FIXTURE.parent.mkdir(parents=True, exist_ok=True)
    FIXTURE.write_text(json.dumps(fixture, indent=1) + "\n")
    print(
        f"wrote {FIXTURE} ({len(fixture['cases'])} cases, stonesoup {fixture['stonesoup_version']})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
