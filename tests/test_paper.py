"""Tests of the paper reproduction (tracker.experiments.paper and the ``tracker paper``
sub-command, tracker.commands.paper).

The steady-state covariance, the covariance samplers and the pair distances are library pieces
with their own tests (test_steady_state.py, test_simulation.py, test_distances.py).
"""

from __future__ import annotations

import argparse
import json
import math
import os

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are
from scipy.stats import multivariate_normal

from tracker.association import batch_assignment
from tracker.commands.paper import register, run, usable_cpus
from tracker.errors import InputError
from tracker.experiments.paper import PAPER_VALUES, PaperSettings, run_experiment, table_cells
from tracker.experiments.paper.counting import count_correct
from tracker.experiments.paper.draws import draw_scenarios
from tracker.experiments.paper.matrices import block_cost_matrices
from tracker.experiments.paper.run import block_rng, run_block
from tracker.filters.measurement import H1
from tracker.filters.motion import cv_noise_gain, cv_transition

SOLVER_PARAMS = [
    "scipy",
    pytest.param(
        "jv", marks=pytest.mark.skipif(not batch_assignment.HAVE_NUMBA, reason="needs numba")
    ),
]

# --------------------------------------------------------------------------------------------
# Distance matrices
# --------------------------------------------------------------------------------------------


def test_draws_follow_the_settings():
    """Truth in the state volume, R and V eigenvalues in their ranges, the arbitrary P^- a
    frame rotation of independent position and velocity variances."""
    s = PaperSettings(r_var=(1.0, 2.0), v_var=(3.0, 4.0), p_pos_var=(5.0, 6.0), p_vel_var=(7, 8))
    d = draw_scenarios(np.random.default_rng(9), s, 50, 10)
    assert d.truth.shape == (50, 10, 4) and d.e_state.shape == (50, 10, 4)
    assert np.all(np.abs(d.truth[..., :2]) <= 20.0) and np.all(np.abs(d.truth[..., 2:]) <= 40.0)
    for C, (lo, hi) in ((d.R, s.r_var), (d.V, s.v_var)):
        w = np.linalg.eigvalsh(C)
        assert np.all((w > lo - 1e-9) & (w < hi + 1e-9))
    P = d.P_arbitrary
    assert np.all(P[..., :2, 2:] == 0.0)
    wp, Up = np.linalg.eigh(P[..., :2, :2])
    wv, Uv = np.linalg.eigh(P[..., 2:, 2:])
    assert np.all((wp > 5.0 - 1e-9) & (wp < 6.0 + 1e-9))
    assert np.all((wv > 7.0 - 1e-9) & (wv < 8.0 + 1e-9))
    # one angle for both blocks: the principal axes of the two blocks are parallel or orthogonal
    cos = np.abs(np.sum(Up[..., :, 0] * Uv[..., :, 0], axis=-1))
    assert np.all((np.abs(cos - 1.0) < 1e-6) | (cos < 1e-6))


def _reference_pair(z, zp, S):
    """(d2_Maha, d2_AssoLL) from scipy.stats.multivariate_normal.logpdf (independent path)."""
    S = np.atleast_2d(S)
    ll = multivariate_normal(mean=np.atleast_1d(zp), cov=S).logpdf(np.atleast_1d(z))
    asso = -2.0 * ll
    maha = asso - np.linalg.slogdet(S)[1] - S.shape[0] * math.log(2 * math.pi)
    return maha, asso


def test_block_matrices_mixed_rule_against_logpdf():
    """Odd/odd pairs (1-based) use H11 on z_j[0] with R_j[0, 0]; every other pair is 2-D H1."""
    s = PaperSettings()
    rng = np.random.default_rng(5)
    draw = draw_scenarios(rng, s, 1, 4)
    costs = block_cost_matrices(s, draw, [("arbitrary", "H1+H11"), ("steady-state", "H1")])
    P = draw.P_arbitrary[0]
    truth = draw.truth[0]
    x_pred = truth + np.einsum("nij,nj->ni", np.linalg.cholesky(P), draw.e_state[0])
    R = draw.R[0]
    z = truth[:, :2] + np.einsum("nij,nj->ni", np.linalg.cholesky(R), draw.e_meas[0])
    odd = np.arange(1, 5) % 2 == 1  # the paper's 1-based numbering
    mask = odd[:, None] & odd[None, :]
    assert mask[0, 0] and mask[0, 2] and mask[2, 2] and not mask[1, 1] and not mask[0, 1]
    for i in range(4):
        for j in range(4):
            if mask[i, j]:
                m, a = _reference_pair(z[j, 0], x_pred[i, 0], P[i, 0, 0] + R[j, 0, 0])
                n = 1
            else:
                m, a = _reference_pair(z[j], x_pred[i, :2], P[i, :2, :2] + R[j])
                n = 2
            assert costs[("arbitrary", "H1+H11", "maha")][0, i, j] == pytest.approx(m, rel=1e-9)
            assert costs[("arbitrary", "H1+H11", "asso-ll")][0, i, j] == pytest.approx(a, rel=1e-9)
            no2pi = costs[("arbitrary", "H1+H11", "asso-ll-no-2pi")][0, i, j]
            assert no2pi == pytest.approx(a - n * math.log(2 * math.pi), rel=1e-9)
    # the steady-state H1 matrices use the DARE covariance
    F, G, H = cv_transition(s.dt), cv_noise_gain(s.dt), H1.H
    Pss = np.stack([solve_discrete_are(F.T, H.T, G @ draw.V[0, i] @ G.T, R[i]) for i in range(4)])
    xs = truth + np.einsum("nij,nj->ni", np.linalg.cholesky(Pss), draw.e_state[0])
    m, a = _reference_pair(z[1], xs[0, :2], Pss[0, :2, :2] + R[1])
    assert costs[("steady-state", "H1", "asso-ll")][0, 0, 1] == pytest.approx(a, rel=1e-9)


# --------------------------------------------------------------------------------------------
# Correct assignment rate
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("solver", ["scipy", "auto"])
def test_count_correct_hand_made_3x3(solver):
    # rows 0 and 1 are cheaper swapped (0 + 0 < 1 + 1), row 2 keeps its own column
    swapped = np.array([[1.0, 0.0, 5.0], [0.0, 1.0, 5.0], [5.0, 5.0, 0.0]])
    assert count_correct(swapped[None], 3, solver) == 1
    # row 0's minimum is column 1, but taking it forces a 9 on row 1: the identity (3) is optimal
    tempting = np.array([[1.0, 0.5, 9.0], [9.0, 1.0, 9.0], [9.0, 9.0, 1.0]])
    assert count_correct(tempting[None], 3, solver) == 3
    # the 3-cycle 0->1->2->0 costs 1.5 < 3: nobody gets its own measurement
    cycle = np.array([[1.0, 0.5, 9.0], [9.0, 1.0, 0.5], [0.5, 9.0, 1.0]])
    assert count_correct(cycle[None], 3, solver) == 0
    own = np.array([[0.1, 3.0, 3.0], [3.0, 0.1, 3.0], [3.0, 3.0, 0.1]])
    assert count_correct(np.stack([swapped, own, cycle]), 3, solver) == 1 + 3 + 0
    # the leading 2 x 2 problem of the swapped matrix: the swap costs 0 < 2
    assert count_correct(swapped[None], 2, solver) == 0


def test_table_cells_are_the_42_cells_with_paper_values():
    cells = table_cells()
    assert len(cells) == 42 and len(set(cells)) == 42
    assert [sum(c.table == t for c in cells) for t in (1, 2, 3, 4)] == [12, 12, 9, 9]
    assert all(c.paper_percent is not None for c in cells)
    assert PAPER_VALUES[(1, 10, "H1", "maha")] == 79.3
    assert PAPER_VALUES[(4, 50, "H1+H11", "asso-ll-no-2pi")] == 28.2


# --------------------------------------------------------------------------------------------
# Reproducibility, CLI, JSON
# --------------------------------------------------------------------------------------------

SMALL = PaperSettings(batches=2, scenarios_per_batch=150, seed=3, rng_block=40)


def test_same_seed_same_results_and_worker_count_does_not_matter():
    a = run_experiment(SMALL, workers=1)
    b = run_experiment(SMALL, workers=1, blocks_per_task=1)
    c = run_experiment(SMALL, workers=2)
    rates = [[r.batch_rates for r in x.cells] for x in (a, b, c)]
    assert rates[0] == rates[1] == rates[2]
    other = run_experiment(PaperSettings(batches=2, scenarios_per_batch=150, seed=4), workers=1)
    assert [r.batch_rates for r in other.cells] != rates[0]


def _args(*argv):
    parser = argparse.ArgumentParser(prog="tracker")
    register(parser.add_subparsers(dest="command"))
    return parser.parse_args(["paper", *argv])


def test_cli_json_schema(tmp_path, capsys):
    out = tmp_path / "paper.json"
    small = ("--batches", "2", "--scenarios-per-batch", "60", "--workers", "1", "--quiet")
    args = _args(*small, "--json", str(out))
    assert run(args) == 0
    printed = capsys.readouterr().out
    assert "Table 1" in printed and "Table 4" in printed and "79.3" in printed
    data = json.loads(out.read_text())
    assert set(data) == {"settings", "results"}
    assert data["settings"]["batches"] == 2 and data["settings"]["scenarios_per_batch"] == 60
    recs = data["results"]
    assert len(recs) == 42
    keys = {"table", "covariance", "n_tracks", "measurement", "distance", "correct_rate"}
    seen = set()
    for r in recs:
        assert set(r) == keys | {"batch_std"}
        assert r["table"] in (1, 2, 3, 4)
        assert r["covariance"] == ("steady-state" if r["table"] in (1, 3) else "arbitrary")
        assert r["n_tracks"] in (10, 30, 50)
        if r["table"] <= 2:
            assert r["measurement"] in ("H1", "H2") and r["distance"] in ("maha", "asso-ll")
        else:
            assert r["measurement"] == "H1+H11"
            assert r["distance"] in ("maha", "asso-ll", "asso-ll-no-2pi")
        assert 0.0 <= r["correct_rate"] <= 1.0 and 0.0 <= r["batch_std"] <= 1.0
        seen.add((r["table"], r["n_tracks"], r["measurement"], r["distance"]))
    assert len(seen) == 42
    assert [p.name for p in tmp_path.iterdir()] == ["paper.json"]  # no temporary file left


@pytest.mark.parametrize(
    "argv, where",
    [
        (["--batches", "0"], "--batches"),
        (["--scenarios-per-batch", "-1"], "--scenarios-per-batch"),
        (["--workers", "0"], "--workers"),
        (["--workers", "100000"], "--workers"),
        (["--r-var", "2", "1"], "--r-var"),
        (["--v-var", "0", "1"], "--v-var"),
        (["--dt", "0"], "--dt"),
        (["--n-tracks", "1"], "--n-tracks"),
        (["--json", "/nonexistent-dir-for-tracker/out.json"], "--json"),
    ],
)
def test_cli_bad_options_raise_input_error(argv, where):
    with pytest.raises(InputError) as info:
        run(_args(*argv, "--quiet"))
    assert where in str(info.value)


@pytest.mark.parametrize(
    "field, value",
    [
        ("batches", 0),
        ("scenarios_per_batch", 1.5),
        ("seed", -1),
        ("n_tracks", (1, 10)),
        ("dt", math.inf),
        ("r_var", (2.0, 1.0)),
        ("p_vel_var", (0.0, 1.0)),
        ("pos_half_width", 0.0),
        ("rng_block", 0),
    ],
)
def test_settings_errors_name_the_field_not_a_flag(field, value):
    with pytest.raises(InputError) as info:
        PaperSettings(**{field: value}).validate()
    assert info.value.where == field


def test_run_experiment_names_the_workers_parameter():
    with pytest.raises(InputError) as info:
        run_experiment(PaperSettings(batches=1, scenarios_per_batch=5), workers=0)
    assert info.value.where == "workers"


def test_cli_solver_option(capsys, monkeypatch):
    small = ("--batches", "2", "--scenarios-per-batch", "20", "--n-tracks", "3", "--quiet")
    assert run(_args(*small, "--solver", "scipy", "--workers", "1")) == 0
    assert "1 worker(s), scipy solver" in capsys.readouterr().out
    monkeypatch.setattr(batch_assignment, "HAVE_NUMBA", False)
    with pytest.raises(InputError, match="needs numba") as info:
        run(_args(*small, "--solver", "jv"))
    assert "--solver" in str(info.value)
    assert run(_args(*small)) == 0  # auto falls back to scipy; all usable CPUs
    assert f"{usable_cpus()} worker(s), scipy solver" in capsys.readouterr().out


def test_plots(tmp_path):
    pytest.importorskip("matplotlib")
    from tracker.experiments.paper.plots import draw_all

    paths = draw_all(str(tmp_path / "figs"))
    assert [os.path.basename(p) for p in paths] == [
        "fig_Stealing_Measurements.png",
        "fig_Association_simulation.png",
        "fig_Maha_and_innovation.png",
    ]
    from test_compare import assert_drawn

    for p in paths:
        assert_drawn(p)  # decodes, readable size, a drawn plot (not only the PNG magic bytes)


# --------------------------------------------------------------------------------------------
# The paper's claims at reduced scale
# --------------------------------------------------------------------------------------------

#: Assignment errors come in swaps and cycles, so the per-track outcomes of one scenario are
#: positively correlated; the binomial variance is inflated by this factor (a conservative
#: bound: a wrong track implies at least one other wrong track, so at most a factor 2 in the
#: count variance for pairs, a little more for longer cycles).
CORRELATION_INFLATION = 3.0
Z = 3.5  # one-sided normal quantile: about 2e-4 per comparison


def _sigma(rate: float, n_tracks: int, scenarios: int) -> float:
    """Standard deviation [pp] of a cell's rate from the (inflated) binomial variance."""
    return 100.0 * math.sqrt(CORRELATION_INFLATION * rate * (1 - rate) / (n_tracks * scenarios))


@pytest.fixture(scope="module")
def reduced():
    s = PaperSettings(batches=2, scenarios_per_batch=1500, seed=2024)
    res = run_experiment(s, workers=2)
    by = {
        (c.cell.table, c.cell.n_tracks, c.cell.measurement, c.cell.distance): c for c in res.cells
    }
    return s, by


def _pp(c) -> float:
    return 100.0 * c.correct_rate


def test_reduced_scale_cells_near_the_paper(reduced):
    s, by = reduced
    m = s.batches * s.scenarios_per_batch
    for (table, n, meas, dist), c in by.items():
        margin = 1.0 + Z * _sigma(c.correct_rate, n, m)
        assert abs(c.difference_pp) < margin, (table, n, meas, dist, _pp(c), c.paper_percent)


def test_reduced_scale_claim_steady_state_asso_beats_maha_by_two_points(reduced):
    s, by = reduced
    m = s.batches * s.scenarios_per_batch
    for n in (10, 30, 50):
        for meas in ("H1", "H2"):
            a, b = by[(1, n, meas, "asso-ll")], by[(1, n, meas, "maha")]
            # the difference of two cells is at most as noisy as the sum of their sigmas
            margin = Z * (_sigma(a.correct_rate, n, m) + _sigma(b.correct_rate, n, m))
            assert _pp(a) - _pp(b) > 2.0 - margin, (n, meas)
    # pooled over the six columns the advantage is well above two points
    diffs = [
        _pp(by[(1, n, h, "asso-ll")]) - _pp(by[(1, n, h, "maha")])
        for n in (10, 30, 50)
        for h in ("H1", "H2")
    ]
    assert np.mean(diffs) > 2.0


def test_reduced_scale_claim_arbitrary_2d_asso_and_maha_within_noise(reduced):
    s, by = reduced
    m = s.batches * s.scenarios_per_batch
    for n in (10, 30, 50):
        for meas in ("H1", "H2"):
            a, b = by[(2, n, meas, "asso-ll")], by[(2, n, meas, "maha")]
            margin = 0.4 + Z * (_sigma(a.correct_rate, n, m) + _sigma(b.correct_rate, n, m)) / 2
            assert abs(_pp(a) - _pp(b)) < margin, (n, meas)


def test_reduced_scale_claim_mixed_tables_order(reduced):
    s, by = reduced
    m = s.batches * s.scenarios_per_batch
    gaps = []
    for table in (3, 4):
        for n in (10, 30, 50):
            a = by[(table, n, "H1+H11", "asso-ll")]
            b = by[(table, n, "H1+H11", "asso-ll-no-2pi")]
            c = by[(table, n, "H1+H11", "maha")]
            sab = Z * (_sigma(a.correct_rate, n, m) + _sigma(b.correct_rate, n, m))
            sbc = Z * (_sigma(b.correct_rate, n, m) + _sigma(c.correct_rate, n, m))
            assert _pp(a) - _pp(b) > -sab, (table, n)
            assert _pp(b) - _pp(c) > sbc, (table, n)  # a large, clearly resolved gap
            gaps.append(_pp(a) - _pp(b))
    assert np.mean(gaps) > 0.0  # pooled: the n ln 2pi term helps


@pytest.mark.parametrize("solver", SOLVER_PARAMS)
def test_count_correct_equals_plain_scipy_and_brute_force(solver):
    """Both solvers of run_block (jv; column-reduced scipy) keep the optimal assignment."""
    from itertools import permutations

    from scipy.optimize import linear_sum_assignment

    rng = np.random.default_rng(11)
    mats = rng.gamma(2.0, 3.0, size=(40, 6, 6)) + rng.normal(0, 5, size=(40, 1, 6))
    perms = np.array(list(permutations(range(5))))
    for n in (5, 6):
        expected = 0
        for m in mats:
            cols = linear_sum_assignment(m[:n, :n])[1]
            expected += int(np.count_nonzero(cols == np.arange(n)))
            if n == 5:
                best = perms[np.argmin(m[np.arange(5), perms].sum(axis=1))]
                assert (best == cols).all()
        assert count_correct(mats, n, solver) == expected
    # a planted optimum that is not the identity
    swapped = np.array([[[1.0, 0.0, 5.0], [0.0, 1.0, 5.0], [5.0, 5.0, 0.0]]])
    assert count_correct(swapped, 3, solver) == 1


@pytest.mark.parametrize("solver", SOLVER_PARAMS)
def test_run_block_equals_full_block_matrices(solver):
    """The chunked run_block counts equal scipy's Munkres on the whole-block matrices."""
    from scipy.optimize import linear_sum_assignment

    s = PaperSettings(batches=1, scenarios_per_batch=25, seed=2, rng_block=25, n_tracks=(4, 8))
    cells = table_cells(s.n_tracks)
    got = run_block(s, 0, 0, cells, solver=solver)
    rng = np.random.default_rng(np.random.SeedSequence(2, spawn_key=(0, 0)))
    assert block_rng(s, 0, 0).random() == rng.random()
    rng = np.random.default_rng(np.random.SeedSequence(2, spawn_key=(0, 0)))
    costs = block_cost_matrices(s, draw_scenarios(rng, s, 25, 8))
    want = []
    for c in cells:
        mat = costs[(c.covariance, c.measurement, c.distance)][:, : c.n_tracks, : c.n_tracks]
        n = c.n_tracks
        want.append(sum(int((linear_sum_assignment(m)[1] == np.arange(n)).sum()) for m in mat))
    assert got.tolist() == want


@pytest.mark.skipif(not batch_assignment.HAVE_NUMBA, reason="needs numba")
def test_solver_does_not_change_results():
    """jv and scipy give the same counts in every batch of every cell (paper N, reduced scale)."""
    s = PaperSettings(batches=2, scenarios_per_batch=200, seed=7, rng_block=100)
    a = run_experiment(s, workers=1, solver="jv")
    b = run_experiment(s, workers=1, solver="scipy")
    assert [r.batch_rates for r in a.cells] == [r.batch_rates for r in b.cells]
    assert (a.solver, b.solver) == ("jv", "scipy")


@pytest.mark.parametrize(
    ("flags", "expect"),
    [
        (["--scenarios-per-batch", "10000000000000"], "--scenarios-per-batch: must be at most"),
        (
            ["--batches", "100000", "--scenarios-per-batch", "10000"],
            "batches x scenarios_per_batch",
        ),
        (["--batches", "0"], "--batches: must be an integer >= 1"),
    ],
)
def test_absurd_sizes_fail_at_once(flags, expect, capsys):
    from tracker.cli import main

    assert main(["paper", *flags, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expect in err


def test_standard_error_and_narrow_tables(reduced):
    """A cell's standard error: the binomial sqrt(p (1 - p) / (N x scenarios x batches)) worked
    by hand, or the batches' std / sqrt(batches) when larger; the tables fit 100 columns and
    say how many cells are beyond 3 standard errors."""
    import math

    from tracker.experiments.paper.results import CellResult, PaperResults
    from tracker.experiments.paper.tables import format_tables, standard_error

    s, by = reduced
    c = by[(1, 10, "H1", "maha")]
    binomial = math.sqrt(c.correct_rate * (1 - c.correct_rate) / (10 * 1500 * 2))
    assert standard_error(c, s) == pytest.approx(max(c.batch_std / math.sqrt(2), binomial))
    wide = CellResult(c.cell, 0.8, 0.5, (0.3, 1.3))
    assert standard_error(wide, s) == pytest.approx(0.5 / math.sqrt(2))
    narrow = CellResult(c.cell, 0.8, 0.0, (0.8, 0.8))
    assert standard_error(narrow, s) == pytest.approx(math.sqrt(0.16 / 30000))
    text = format_tables(PaperResults(s, tuple(by.values())))
    assert max(len(line) for line in text.splitlines()) <= 100
    assert "cells off by more than 3 standard errors:" in text
