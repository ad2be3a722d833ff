"""Tests of the breakdown of the wrong assignments (tracker.experiments.paper.breakdown,
``tracker paper --breakdown``) and of the other reading of the mixed tables
(``--mixed-reading per-measurement``)."""

from __future__ import annotations

import argparse
import json
import math
from itertools import permutations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from scipy.stats import multivariate_normal

from tracker.association import batch_assignment
from tracker.cli import main
from tracker.commands.paper import register, run
from tracker.errors import InputError
from tracker.experiments.paper import PaperSettings, run_experiment, table_cells
from tracker.experiments.paper.breakdown import (
    GROUPS,
    confusion_counts,
    confusion_pairs,
    pair_dimensions,
    true_ranks,
    wrong_counts,
)
from tracker.experiments.paper.cells import MIXED_KEYS, PER_MEASUREMENT, PER_PAIR, READINGS, Cell
from tracker.experiments.paper.counting import assign
from tracker.experiments.paper.draws import draw_scenarios
from tracker.experiments.paper.matrices import block_cost_matrices
from tracker.experiments.paper.run import run_block_counts
from tracker.experiments.paper.tables import format_breakdown, format_tables

SOLVERS = [
    "scipy",
    pytest.param(
        "jv", marks=pytest.mark.skipif(not batch_assignment.HAVE_NUMBA, reason="needs numba")
    ),
]

# --------------------------------------------------------------------------------------------
# A hand-worked case
# --------------------------------------------------------------------------------------------

#: Six tracks (rows) and their measurements (columns). Its optimum, cost 1.8 (brute force
#: below; the identity costs 16.5), swaps 0 <-> 1 (0 + 0), 2 <-> 4 (1.0 + 0.1) and 3 <-> 5
#: (0.2 + 0.5): every track is wrong. The true pair's rank in its row (1 + smaller entries):
#: row 0: d00 = 1 > 0 -> 2; row 1 -> 2; row 2: d22 = 0.5 is the row's smallest -> 1 (the
#: track loses its nearest measurement to track 4, for which it is cheap); row 3: d33 = 4 >
#: 3, 0.2 -> 3; row 4: d44 = 5 > 0.1 -> 2; row 5: d55 = 5 > 3, 3, 3, 0.5 -> 5 (">3").
HAND = np.array(
    [
        [1.0, 0.0, 9.0, 9.0, 9.0, 9.0],
        [0.0, 1.0, 9.0, 9.0, 9.0, 9.0],
        [9.0, 9.0, 0.5, 9.0, 1.0, 9.0],
        [9.0, 9.0, 9.0, 4.0, 3.0, 0.2],
        [9.0, 9.0, 0.1, 9.0, 5.0, 9.0],
        [3.0, 3.0, 3.0, 0.5, 9.0, 5.0],
    ]
)
HAND_COLS = [1, 0, 4, 5, 2, 3]


def test_hand_case_optimum_by_brute_force():
    costs = {p: HAND[np.arange(6), list(p)].sum() for p in permutations(range(6))}
    ranked = sorted(costs, key=costs.get)
    assert list(ranked[0]) == HAND_COLS and costs[ranked[0]] == pytest.approx(1.8)
    assert costs[ranked[1]] > 1.8 + 1.0  # a unique optimum
    assert costs[tuple(range(6))] == pytest.approx(16.5)


@pytest.mark.parametrize("solver", SOLVERS)
def test_hand_case_breakdown(solver):
    """Classes worked by hand from the swaps 0<->1, 2<->4, 3<->5 (0-based; the paper's odd
    tracks and measurements are 0, 2, 4).

    per-pair reading (1-D iff i and j are both 0-based even), chosen/true:
      row 0 -> 1: (0,1) 2-D, (0,0) 1-D: 2/1; row 1 -> 0: 2/2; row 2 -> 4: (2,4) 1-D, (2,2)
      1-D: 1/1; row 3 -> 5: 2/2; row 4 -> 2: 1/1; row 5 -> 3: 2/2.
    per-measurement reading (1-D iff j is 0-based even):
      row 0 -> 1: 2/1; row 1 -> 0: 1/2; row 2 -> 4: 1/1; row 3 -> 5: 2/2; row 4 -> 2: 1/1;
      row 5 -> 3: 2/2.
    parity: same for rows 2 -> 4, 3 -> 5, 4 -> 2 and 5 -> 3, different for 0 -> 1 and 1 -> 0.
    """
    cols = assign(HAND[None], 6, solver)
    assert cols.tolist() == [HAND_COLS]
    ranks = true_ranks(HAND[None], 6)
    assert ranks.tolist() == [[2, 2, 1, 3, 2, 5]]
    rank = [1, 3, 1, 1]  # ranks 1, 2, 3, >3
    parity = [4, 2]  # same, different
    want = {
        ("H1", PER_PAIR): [0, 0, 0, 6],
        ("H1+H11", PER_PAIR): [2, 0, 1, 3],
        ("H1+H11", PER_MEASUREMENT): [2, 1, 1, 2],
    }
    for (meas, reading), dimension in want.items():
        got = wrong_counts(cols, ranks, pair_dimensions(6, meas, reading))
        assert got.tolist() == dimension + parity + rank, (meas, reading)
    # the leading 4 x 4 problem: 0 <-> 1 swapped (0 + 0 < 1 + 1), 2 and 3 keep their own (the
    # only other columns are 9s), so only rows 0 and 1 are wrong, each of rank 2
    cols4 = assign(HAND[None], 4, solver)
    assert cols4.tolist() == [[1, 0, 2, 3]]
    got = wrong_counts(cols4, true_ranks(HAND[None], 4), pair_dimensions(4, "H1+H11"))
    assert got.tolist() == [0, 0, 1, 1] + [0, 2] + [0, 2, 0, 0]


def test_hand_case_confusion_and_batch():
    """A second distance that keeps tracks 0, 1, 3 and 5 (their rows made diagonal) and still
    swaps 2 <-> 4: wrong under the first only 4, under the second only 0, both 2; the counts
    of a batch of two problems are the sums of the two."""
    other = HAND.copy()
    for i in (0, 1, 3, 5):
        other[i] = 9.0
        other[i, i] = 0.0
    a = assign(HAND[None], 6, "scipy")
    b = assign(other[None], 6, "scipy")
    assert b.tolist() == [[0, 1, 4, 3, 2, 5]]
    assert confusion_counts(a, b).tolist() == [4, 0, 2]
    assert confusion_counts(b, a).tolist() == [0, 4, 2]
    assert confusion_counts(a, a).tolist() == [0, 0, 6]
    both = np.concatenate([a, b])
    ranks = true_ranks(np.stack([HAND, other]), 6)
    dims = pair_dimensions(6, "H1+H11")
    got = wrong_counts(both, ranks, dims)
    sep = wrong_counts(a, ranks[:1], dims) + wrong_counts(b, ranks[1:], dims)
    assert got.tolist() == sep.tolist()
    # the second problem alone: rows 2 and 4, 1-D/1-D, same parity, ranks 1 and 2
    assert wrong_counts(b, ranks[1:], dims).tolist() == [2, 0, 0, 0] + [2, 0] + [1, 1, 0, 0]


def test_pair_dimensions_and_confusion_pairs():
    d = pair_dimensions(4, "H1+H11", PER_PAIR)
    assert d.tolist() == [[1, 2, 1, 2], [2, 2, 2, 2], [1, 2, 1, 2], [2, 2, 2, 2]]
    d = pair_dimensions(4, "H1+H11", PER_MEASUREMENT)
    assert d.tolist() == [[1, 2, 1, 2]] * 4
    assert (pair_dimensions(3, "H2") == 2).all()
    with pytest.raises(ValueError):
        pair_dimensions(3, "H1+H11", "per-track")
    cells = table_cells((10, 30, 50), READINGS)
    pairs = confusion_pairs(cells)
    # maha/asso in the 6 + 6 columns of the 2-D tables; 2 x 3 x 2 x 2 (tables, N, two pairs
    # each, readings) in the mixed ones
    assert len(pairs) == 12 + 24
    for a, b in pairs:
        ca, cb = cells[a], cells[b]
        assert (ca.table, ca.n_tracks, ca.measurement, ca.reading) == (
            cb.table,
            cb.n_tracks,
            cb.measurement,
            cb.reading,
        )
        assert (ca.distance, cb.distance) in {("maha", "asso-ll"), ("asso-ll", "asso-ll-no-2pi")}


# --------------------------------------------------------------------------------------------
# The other reading's measurement models
# --------------------------------------------------------------------------------------------


def _minus_2_logpdf(z, mean, cov):
    return -2.0 * multivariate_normal(mean=np.atleast_1d(mean), cov=np.atleast_2d(cov)).logpdf(
        np.atleast_1d(z)
    )


def test_per_measurement_reading_models_against_logpdf():
    """Every pair with an odd measurement j (1-based: 0-based 0, 2, ...) is 1-D, H11 on z_j[0]
    with R_j[0, 0], for every track, odd or even; every other pair is the 2-D H1 pair."""
    s = PaperSettings()
    draw = draw_scenarios(np.random.default_rng(8), s, 1, 5)
    key = MIXED_KEYS[PER_MEASUREMENT]
    costs = block_cost_matrices(s, draw, [("arbitrary", key)])
    P, truth, R = draw.P_arbitrary[0], draw.truth[0], draw.R[0]
    x_pred = truth + np.einsum("nij,nj->ni", np.linalg.cholesky(P), draw.e_state[0])
    z = truth[:, :2] + np.einsum("nij,nj->ni", np.linalg.cholesky(R), draw.e_meas[0])
    log2pi = math.log(2 * math.pi)
    for i in range(5):
        for j in range(5):
            if (j + 1) % 2 == 1:
                S = P[i, 0, 0] + R[j, 0, 0]
                a = _minus_2_logpdf(z[j, 0], x_pred[i, 0], S)
                m = (z[j, 0] - x_pred[i, 0]) ** 2 / S
                n = 1
            else:
                S = P[i, :2, :2] + R[j]
                a = _minus_2_logpdf(z[j], x_pred[i, :2], S)
                dz = z[j] - x_pred[i, :2]
                m = dz @ np.linalg.solve(S, dz)
                n = 2
            assert costs[("arbitrary", key, "asso-ll")][0, i, j] == pytest.approx(a, rel=1e-9)
            assert costs[("arbitrary", key, "maha")][0, i, j] == pytest.approx(m, rel=1e-9)
            no2pi = costs[("arbitrary", key, "asso-ll-no-2pi")][0, i, j]
            assert no2pi == pytest.approx(a - n * log2pi, rel=1e-9)
    # the two readings share the 2-D pairs and differ where exactly one of i, j is odd
    per_pair = block_cost_matrices(s, draw, [("arbitrary", "H1+H11")])
    a_pp = per_pair[("arbitrary", "H1+H11", "asso-ll")][0]
    a_pm = costs[("arbitrary", key, "asso-ll")][0]
    same = a_pp == a_pm
    odd = np.arange(5) % 2 == 0  # 0-based indices of the paper's odd numbers
    assert (same == (odd[None, :] == odd[:, None]) | ~odd[None, :]).all()


def test_per_measurement_reading_n_ln_2pi_is_a_column_constant():
    """Under the other reading d2_AssoLL - (d2_AssoLL - n ln 2pi) = n_j ln 2pi depends on the
    measurement only; every assignment uses each column once, so the term shifts every
    assignment's cost by the same sum and cannot change the optimum. Under the paper's
    reading it is not a sum of row and column constants (the 2 x 2 minor of rows 0, 1 and
    columns 0, 1 is ln 2pi, not 0)."""
    s = PaperSettings()
    draw = draw_scenarios(np.random.default_rng(3), s, 4, 6)
    log2pi = math.log(2 * math.pi)
    for reading in READINGS:
        key = MIXED_KEYS[reading]
        c = block_cost_matrices(s, draw, [("steady-state", key)])
        diff = c[("steady-state", key, "asso-ll")] - c[("steady-state", key, "asso-ll-no-2pi")]
        n = pair_dimensions(6, "H1+H11", reading)
        assert diff == pytest.approx(np.broadcast_to(n * log2pi, diff.shape), rel=1e-12)
        minor = n[0, 0] - n[0, 1] - n[1, 0] + n[1, 1]
        assert minor == (-1 if reading == PER_PAIR else 0)


# --------------------------------------------------------------------------------------------
# The breakdown of a run: sums, unchanged cells
# --------------------------------------------------------------------------------------------

SMALL = PaperSettings(batches=2, scenarios_per_batch=120, seed=5, rng_block=50)


@pytest.fixture(scope="module")
def plain_and_breakdown():
    import dataclasses

    plain = run_experiment(SMALL, workers=1)
    both = dataclasses.replace(SMALL, mixed_reading="both")
    full = run_experiment(both, workers=2, breakdown=True)
    return plain, full


def test_breakdown_leaves_the_cells_unchanged(plain_and_breakdown):
    """With --breakdown and both readings, the 42 cells of the paper's reading have the same
    per-batch rates as the plain run (its counts come from the solver's diagonal count)."""
    plain, full = plain_and_breakdown
    first = {r.cell: r.batch_rates for r in full.cells}
    assert len(full.cells) == 42 + 18
    for r in plain.cells:
        assert first[r.cell] == r.batch_rates, r.cell


def test_breakdown_sums_equal_the_error_counts(plain_and_breakdown):
    """Every group of every cell adds up to the cell's errors, scenarios x N x (1 - rate) of the
    plain run; the confusion's first only + both and second only + both are the two cells'
    errors."""
    plain, full = plain_and_breakdown
    rates = {r.cell: r.correct_rate for r in full.cells}
    for r in plain.cells:
        rates[r.cell] = r.correct_rate
    errors = {}
    for b in full.breakdown:
        tracks = SMALL.batches * SMALL.scenarios_per_batch * b.cell.n_tracks
        expected = tracks - round(rates[b.cell] * tracks)
        assert b.tracks == tracks and b.errors == expected, b.cell
        for group, names in GROUPS.items():
            assert set(b.counts[group]) == set(names)
            assert sum(b.counts[group].values()) == expected, (b.cell, group)
        errors[b.cell] = expected
        if not b.cell.mixed:
            assert b.counts["dimension"]["2/2"] == expected
        elif b.cell.reading == PER_PAIR:
            assert b.counts["dimension"]["1/2"] == 0  # an even track's pairs are all 2-D
        else:
            # a permutation takes as many odd tracks to even measurements as the reverse
            assert b.counts["dimension"]["1/2"] == b.counts["dimension"]["2/1"]
    assert len(full.confusion) == 36
    for c in full.confusion:
        assert c.first_only + c.both == errors[c.first]
        assert c.second_only + c.both == errors[c.second]
        if c.first.reading == PER_MEASUREMENT and c.second.distance == "asso-ll-no-2pi":
            assert c.first_only == c.second_only == 0  # the column-constant term


@pytest.mark.parametrize("solver", SOLVERS)
def test_run_block_counts_breakdown_against_scipy_on_whole_block(solver):
    """The chunked breakdown of one block equals the classes computed from scipy's optimum
    of the whole-block matrices, class by class and for both readings."""
    s = PaperSettings(
        batches=1,
        scenarios_per_batch=30,
        seed=4,
        rng_block=30,
        n_tracks=(4, 7),
        mixed_reading="both",
    )
    cells = table_cells(s.n_tracks, s.readings)
    got = run_block_counts(s, 0, 0, cells, solver=solver, breakdown=True)
    rng = np.random.default_rng(np.random.SeedSequence(4, spawn_key=(0, 0)))
    wanted = sorted({c.key[:2] for c in cells})
    costs = block_cost_matrices(s, draw_scenarios(rng, s, 30, 7), wanted)
    cols = {}
    for k, c in enumerate(cells):
        n = c.n_tracks
        mat = costs[c.key][:, :n, :n]
        cols[k] = np.array([linear_sum_assignment(m)[1] for m in mat])
        assert got.correct[k] == np.count_nonzero(cols[k] == np.arange(n))
        dims = pair_dimensions(n, c.measurement, c.reading)
        want = np.zeros(10, dtype=np.int64)
        for b in range(30):
            for i in range(n):
                j = cols[k][b, i]
                if j == i:
                    continue
                want[2 * (dims[i, j] - 1) + (dims[i, i] - 1)] += 1
                want[4 if (j - i) % 2 == 0 else 5] += 1
                rank = 1 + sum(mat[b, i, q] < mat[b, i, i] for q in range(n))
                want[6 + min(rank, 4) - 1] += 1
        assert got.wrong is not None and got.wrong[k].tolist() == want.tolist(), c
    assert got.confusion is not None
    for p, (a, b) in enumerate(confusion_pairs(cells)):
        n = cells[a].n_tracks
        wa, wb = cols[a] != np.arange(n), cols[b] != np.arange(n)
        want = [int((wa & ~wb).sum()), int((~wa & wb).sum()), int((wa & wb).sum())]
        assert got.confusion[p].tolist() == want


# --------------------------------------------------------------------------------------------
# Output: tables, JSON, CLI
# --------------------------------------------------------------------------------------------


def test_tables_of_both_readings_and_breakdown_text(plain_and_breakdown):
    _, full = plain_and_breakdown
    text = format_tables(full)
    assert text.count("Table 3") == 2 and text.count("Table 4") == 2
    assert "other reading: every odd measurement 1-D for every track" in text
    assert text.count("n ln 2pi benefit [pp]") == 4
    # the summary over the paper's reading: 42 cells
    assert "of 42" in text
    bd = format_breakdown(full)
    assert max(len(line) for line in (text + "\n" + bd).splitlines()) <= 100
    assert len([line for line in bd.splitlines() if "d2_" in line]) == 60 + 36
    assert format_breakdown(run_experiment(SMALL, workers=1)) == ""


def _args(*argv):
    parser = argparse.ArgumentParser(prog="tracker")
    register(parser.add_subparsers(dest="command"))
    return parser.parse_args(["paper", *argv])


def test_cli_breakdown_json(tmp_path, capsys):
    out = tmp_path / "paper.json"
    small = ("--batches", "2", "--scenarios-per-batch", "40", "--workers", "1", "--quiet")
    assert run(_args(*small, "--breakdown", "--mixed-reading", "both", "--json", str(out))) == 0
    printed = capsys.readouterr().out
    assert "Wrong assignments" in printed and "Confusion" in printed
    data = json.loads(out.read_text())
    assert set(data) == {"settings", "results", "breakdown", "confusion"}
    assert data["settings"]["mixed_reading"] == "both"
    assert len(data["results"]) == 60 and len(data["breakdown"]) == 60
    assert len(data["confusion"]) == 36
    readings = [r.get("reading") for r in data["results"]]
    assert readings.count(None) == 42 and readings.count(PER_MEASUREMENT) == 18
    for rec, res in zip(data["breakdown"], data["results"], strict=True):
        for key in ("table", "n_tracks", "measurement", "distance"):
            assert rec[key] == res[key]
        errors = rec["tracks"] - round(res["correct_rate"] * rec["tracks"])
        assert rec["errors"] == errors
        for group in GROUPS:
            assert sum(rec[group].values()) == errors
    c = data["confusion"][0]
    assert set(c) >= {"first", "second", "tracks", "first_only", "second_only", "both"}
    # without --breakdown the JSON has the cells only, as before the option existed
    assert run(_args(*small, "--json", str(out))) == 0
    assert set(json.loads(out.read_text())) == {"settings", "results"}


@pytest.mark.parametrize(
    ("argv", "expect"),
    [
        (["--mixed-reading", "per-measuremnt"], "--mixed-reading: unknown reading"),
        (["--mixed-reading", ""], "--mixed-reading: unknown reading ''"),
        (["--mixed-reading", "bothh"], "did you mean 'both'?"),
    ],
)
def test_cli_bad_mixed_reading_exit_2(argv, expect, capsys):
    assert main(["paper", *argv, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expect in err and "per-pair, per-measurement, both" in err


def test_cli_breakdown_takes_no_value(capsys):
    with pytest.raises(SystemExit) as info:
        main(["paper", "--breakdown=yes", "--quiet"])
    assert info.value.code == 2
    assert "--breakdown: ignored explicit argument 'yes'" in capsys.readouterr().err


def test_library_errors_name_the_parameter():
    with pytest.raises(InputError) as info:
        PaperSettings(mixed_reading="per-track").validate()
    assert info.value.where == "mixed_reading"
    with pytest.raises(InputError) as info:
        run_experiment(PaperSettings(batches=1, scenarios_per_batch=5), breakdown="yes")  # type: ignore[arg-type]
    assert info.value.where == "breakdown"


def test_cells_of_the_other_reading():
    cells = table_cells((10,), READINGS)
    other = [c for c in cells if c.reading == PER_MEASUREMENT]
    assert len(other) == 6 and all(c.table in (3, 4) and c.mixed for c in other)
    c = Cell(3, 10, "H1+H11", "asso-ll", PER_MEASUREMENT)
    assert c.key == ("steady-state", "H1+H11 per-measurement", "asso-ll")
    assert c.paper_percent == 79.8  # the published value of that table position
    assert Cell(3, 10, "H1+H11", "asso-ll").key == ("steady-state", "H1+H11", "asso-ll")
    assert table_cells() == table_cells((10, 30, 50), (PER_PAIR,))
