"""Single-hypothesis assignment on the association log-likelihood matrix (strategy ``gnn-assoll``).

Costs are -2 x the logarithms of the factors of the joint association probability (paper
eq_joint_association_probability) with V_z = 1 unit, so that minimising a sum of independent
entries maximises the probability:

==========================  ===================================  ============================
event                       log factor                           cost (-2 x)
==========================  ===================================  ============================
detection j hits track i    ln(N(z_j; h(x_i^-), S_ij) V_z P_D)   d2_AssoLL
detection j is false        ln(beta_FD V_z)                      -2 ln beta_FD
detection j is a new track  ln(beta_NT V_z)                      -2 ln beta_NT
track i is missed           ln(1 - P_D)                          -2 ln(1 - P_D)
==========================  ===================================  ============================

(d2_AssoLL = d2_Maha + ln|S| + n ln 2pi - 2 ln P_D, eq_inno_based_distance.)

A factor of probability 0 (a gated-out pair, P_D = 1 for a miss, beta = 0) costs +inf: the event
is impossible and the solver treats the entry as forbidden.

Two matrix forms (paper section III):

* :func:`full_assoll_matrix` (eq_large_assignment_matrix), square of size N_T + 2 N_D: rows are
  the detections, then N_T + N_D missing-detection rows; columns the tracks, N_D false-track and
  N_D new-track columns. Every complete assignment is a joint hypothesis and its cost is exactly
  -2 ln P(theta); but each distinct hypothesis appears many times (the missing rows permute).
* :func:`truncated_assoll_matrix`, N_D x (N_T + 2 N_D): the miss cost is subtracted from the
  track columns, which zeroes the missing rows, which are then dropped; the false/new blocks keep
  their diagonals only. Every assignment of its rows is one distinct hypothesis and its cost is
  the full cost minus the constant N_T (-2 ln(1 - P_D)): the two forms rank the hypotheses alike,
  so the best is the same, and the truncated form's k best (Murty) are the k best distinct
  hypotheses (eq_number_of_hypotheses of them in all).

P_D = 1: a miss is impossible, so -2 ln(1 - P_D) = +inf cannot be subtracted. The truncated
form then requires every track column to be covered. The solver cannot express that directly,
so the track columns are shifted by a finite amount M larger than the cost difference of any two
assignments (:func:`coverage_shift`): every assignment that covers all N_T track columns then
costs less than every one that does not, and among the covering ones the order is unchanged (all
are shifted by N_T M). Assignments that leave a track uncovered are impossible hypotheses and
are discarded; when no covering assignment exists the scan has no possible hypothesis. The
returned costs are recomputed from the original entries (:func:`joint_cost`), never from M.

Ablation of the distance's terms: ``log_det=False`` drops ln|S| and ``dim_term=False`` drops
n ln 2pi from every track entry (:func:`assoll_entries`; options of :class:`GnnAssoLL`,
``tracker: {strategy: gnn-assoll, options: {log_det: false}}`` in a scenario file, or
``tracker compare --strategies gnn-assoll,gnn-assoll:log_det=false``). The false-track,
new-track and miss entries are unchanged. With both dropped the track entry is
d2_Maha - 2 ln P_D. The defaults give the paper's distance; the ablations no longer score
-2 ln P(theta) and serve to measure what each term changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
from numpy.typing import NDArray

from tracker.association.distances import asso_ll_from_maha, neg2_log
from tracker.association.gnn import solve_rectangular
from tracker.association.murty import k_best_assignments
from tracker.association.options import check_bool, check_choice
from tracker.association.pairs import ScanPairs
from tracker.association.sparse_assignment import (
    FEW_PAIRS,
    assigned_pairs_by_component,
    few_pairs_assignment,
)
from tracker.association.strategy import (
    FALSE_TRACK,
    NEW_TRACK,
    Assignment,
    AssociationParams,
)
from tracker.errors import InputError, NoHypothesisError

MatrixForm = Literal["truncated", "full"]

#: The labels of a detection no track takes as np.intp scalars: np.where with them makes an
#: array of labels without a cast.
_FALSE_LABEL, _NEW_LABEL = np.intp(FALSE_TRACK), np.intp(NEW_TRACK)


@dataclass(frozen=True)
class AssoLLEntries:
    """The entries of eq_large_assignment_matrix as costs (-2 x log-probability, V_z = 1).

    hit : float array (N_D, N_T)
        d2_AssoLL of detection j and track i; +inf for pairs outside the gate.
    false, new, miss : float
        -2 ln beta_FD, -2 ln beta_NT and -2 ln(1 - P_D); +inf for a zero probability.
    """

    hit: NDArray[np.float64]
    false: float
    new: float
    miss: float

    @property
    def n_dets(self) -> int:
        """Rows of the matrix: the detections."""
        return int(self.hit.shape[0])

    @property
    def n_tracks(self) -> int:
        """Track columns of the matrix: the tracks."""
        return int(self.hit.shape[1])


def pair_costs(
    pairs: ScanPairs, p_d: float, log_det: bool = True, dim_term: bool = True
) -> NDArray[np.float64]:
    """The track entry of every gated pair (M,): d2_AssoLL = d2_Maha + ln|S| + n ln 2pi
    - 2 ln P_D (eq_inno_based_distance, :func:`~tracker.association.distances.asso_ll_from_maha`).

    ``log_det=False`` leaves out ln|S|, ``dim_term=False`` leaves out n ln 2pi (ablations).
    IMM pairs (:attr:`ScanPairs.log_lik <tracker.association.pairs.ScanPairs>`): -2 ln sum_j
    c_j N(z; z_j, S_j) - 2 ln P_D (docs/imm.md, "Association distance"), which has no
    separate ln|S| or n ln 2pi to leave out.
    """
    if pairs.log_lik is not None:
        if not (log_det and dim_term):
            raise InputError(
                "log_det and dim_term ablations have no meaning for a mixture likelihood",
                "options.log_det" if not log_det else "options.dim_term",
            )
        return -2.0 * pairs.log_lik + neg2_log(p_d)
    return asso_ll_from_maha(
        pairs.d2_maha, pairs.log_det_s, pairs.dim, p_d, log_det=log_det, dim_term=dim_term
    )


def assoll_entries(
    pairs: ScanPairs, params: AssociationParams, log_det: bool = True, dim_term: bool = True
) -> AssoLLEntries:
    """Entries of the association matrices for the gated ``pairs`` of a scan.

    ``log_det`` and ``dim_term`` select the terms of the track entries (:func:`pair_costs`).
    """
    hit = np.full((pairs.n_dets, pairs.n_tracks), np.inf)
    hit[pairs.det, pairs.track] = pair_costs(pairs, params.p_d, log_det, dim_term)
    return AssoLLEntries(
        hit=hit,
        false=neg2_log(params.beta_fd),
        new=neg2_log(params.beta_nt),
        miss=neg2_log(1.0 - params.p_d),
    )


def full_assoll_matrix(pairs: ScanPairs, params: AssociationParams) -> NDArray[np.float64]:
    """The full matrix of eq_large_assignment_matrix as costs, shape (N_T + 2 N_D) squared.

    Rows: N_D detections, then N_T + N_D missing-detection rows. Columns: N_T tracks, N_D
    false-track, N_D new-track columns. A complete assignment's cost is -2 ln P(theta) of the
    joint hypothesis it encodes (eq_joint_association_probability, V_z = 1, without 1/c).
    """
    return _full_from_entries(assoll_entries(pairs, params))


def _full_from_entries(e: AssoLLEntries) -> NDArray[np.float64]:
    n_d, n_t = e.n_dets, e.n_tracks
    size = n_t + 2 * n_d
    a = np.zeros((size, size))
    a[:n_d, :n_t] = e.hit
    a[:n_d, n_t : n_t + n_d] = e.false
    a[:n_d, n_t + n_d :] = e.new
    a[n_d:, :n_t] = e.miss
    return a


def coverage_shift(e: AssoLLEntries) -> float:
    """The finite amount subtracted from the truncated matrix's track columns when P_D = 1.

    M = 1 + sum over detection rows of (largest - smallest finite entry of the row) exceeds the
    cost difference of any two complete assignments, so an assignment that covers every track
    column (N_T shifted entries) is cheaper than any that covers fewer. A solver needs finite
    numbers; M is the documented place where the +inf of ln(1 - P_D) becomes one.
    """
    span = 0.0
    rows = np.concatenate([e.hit, np.full((e.n_dets, 2), [e.false, e.new])], axis=1)
    finite = np.isfinite(rows)
    if finite.any():
        hi = np.where(finite, rows, -np.inf).max(axis=1)
        lo = np.where(finite, rows, np.inf).min(axis=1)
        ok = np.isfinite(hi)
        span = float(np.sum(hi[ok] - lo[ok]))
    return 1.0 + span


def truncated_offset(e: AssoLLEntries) -> float:
    """Amount subtracted from the track columns: -2 ln(1 - P_D), or M of :func:`coverage_shift`
    when P_D = 1 (the truncated form then requires every track to be covered)."""
    return e.miss if math.isfinite(e.miss) else coverage_shift(e)


def _truncated_from_entries(e: AssoLLEntries) -> NDArray[np.float64]:
    n_d, n_t = e.n_dets, e.n_tracks
    a = np.full((n_d, n_t + 2 * n_d), np.inf)
    a[:, :n_t] = e.hit - truncated_offset(e)
    diag = np.arange(n_d)
    a[diag, n_t + diag] = e.false
    a[diag, n_t + n_d + diag] = e.new
    return a


def truncated_assoll_matrix(pairs: ScanPairs, params: AssociationParams) -> NDArray[np.float64]:
    """The truncated matrix, shape (N_D, N_T + 2 N_D) (paper section III).

    Track columns: d2_AssoLL + 2 ln(1 - P_D) (the miss cost subtracted); false-track and new-track
    blocks: -2 ln beta_FD and -2 ln beta_NT on their diagonals, forbidden (+inf) elsewhere. The
    cost of an assignment is -2 ln P(theta) - N_T (-2 ln(1 - P_D)). For P_D = 1 the track columns
    are shifted by :func:`coverage_shift` instead and only assignments covering every track
    column are hypotheses (see the module docstring).
    """
    return _truncated_from_entries(assoll_entries(pairs, params))


def labels_from_truncated(cols: NDArray[np.intp], n_tracks: int, n_dets: int) -> NDArray[np.intp]:
    """Detection labels (track index, FALSE_TRACK, NEW_TRACK) of a truncated-matrix assignment."""
    cols = np.asarray(cols, np.intp)
    out = cols.copy()
    out[cols >= n_tracks] = FALSE_TRACK
    out[cols >= n_tracks + n_dets] = NEW_TRACK
    return out


labels_from_full = labels_from_truncated  # the detection rows of both forms share the columns


def joint_cost(e: AssoLLEntries, det_track: NDArray[np.intp]) -> float:
    """-2 ln P(theta) of the joint hypothesis ``det_track`` (eq_joint_association_probability).

    The sum of its full-matrix entries: hits, false and new detections, and one miss cost per
    track that no detection names (+inf if any factor is impossible).
    """
    det_track = np.asarray(det_track, np.intp)
    hit = det_track >= 0
    total = math.fsum(e.hit[np.flatnonzero(hit), det_track[hit]].tolist())
    n_false = int(np.count_nonzero(det_track == FALSE_TRACK))
    n_new = int(np.count_nonzero(det_track == NEW_TRACK))
    n_miss = e.n_tracks - int(np.count_nonzero(hit))
    for count, c in ((n_false, e.false), (n_new, e.new), (n_miss, e.miss)):
        if count:
            total += count * c
    return total


def covers_all_tracks(det_track: NDArray[np.intp], n_tracks: int) -> bool:
    """Whether the labels ``det_track`` give every one of the ``n_tracks`` tracks a detection
    (needed when P_D = 1 makes a miss impossible)."""
    return int(np.count_nonzero(np.asarray(det_track) >= 0)) == n_tracks


def ranked_hypotheses(e: AssoLLEntries, k: int = 1, form: MatrixForm = "truncated") -> list:
    """The k most probable distinct joint hypotheses as ``(cost, det_track)``, best first.

    ``cost`` is -2 ln P(theta) (:func:`joint_cost`). ``form="truncated"`` ranks them with Murty's
    method on the truncated matrix; ``form="full"`` solves the full matrix (k = 1 only: its
    assignments repeat every hypothesis). Impossible hypotheses are never returned; the list is
    empty when the scan has no possible hypothesis.
    """
    n_d, n_t = e.n_dets, e.n_tracks
    if form == "full":
        if k != 1:
            raise InputError("the full matrix form gives only the best hypothesis (k = 1)", "k")
        cost = _full_from_entries(e)
        try:
            cols, _ = solve_rectangular(cost)
        except ValueError:  # scipy: cost matrix is infeasible
            return []
        labels = labels_from_full(cols[:n_d], n_t, n_d)
        return [(joint_cost(e, labels), labels)]
    if form != "truncated":
        raise InputError(f"unknown matrix form {form!r} (known: truncated, full)", "form")
    cost = _truncated_from_entries(e)
    must_cover = not math.isfinite(e.miss)
    if must_cover and n_d < n_t:
        return []
    if k == 1:
        try:
            cols, _ = solve_rectangular(cost)
        except ValueError:
            return []
        ranked = [cols]
    else:
        ranked = [cols for _, cols in k_best_assignments(cost, k)]
    out = []
    for cols in ranked:
        labels = labels_from_truncated(cols, n_t, n_d)
        if must_cover and not covers_all_tracks(labels, n_t):
            break  # every later assignment leaves a track uncovered too (coverage_shift)
        out.append((joint_cost(e, labels), labels))
    out.sort(key=lambda item: item[0])
    return out


def no_hypothesis_error(e: AssoLLEntries, tracks: str = "its {n} tracks") -> NoHypothesisError:
    """The error for a scan in which every joint hypothesis has probability zero (P_D = 1 when
    -2 ln(1 - P_D) is infinite, else beta_FD = beta_NT = 0). ``tracks`` names the tracks of
    the matrix (``{n}`` is their number)."""
    return NoHypothesisError(not math.isfinite(e.miss), e.n_tracks, e.n_dets, tracks)


@dataclass(frozen=True)
class GnnAssoLL:
    """Asso-LL GNN: the best hypothesis of the association-LL matrix (docs/strategies.md).

    ``form`` selects the truncated matrix (default, smaller and without duplicates) or the full
    matrix of eq_large_assignment_matrix; both give the same best hypothesis. ``assign(k > 1)``
    returns the k best distinct hypotheses (Murty on the truncated matrix). ``Assignment.cost``
    is -2 ln P(theta) with V_z = 1 (the full-matrix cost) in both forms.

    ``log_det`` (default True) includes ln|S| and ``dim_term`` (default True) includes n ln 2pi
    in the track entries; False drops the term (an ablation: the cost is then no longer
    -2 ln P(theta) but the sum of the modified entries).
    """

    name: ClassVar[str] = "gnn-assoll"
    form: MatrixForm = "truncated"
    log_det: bool = True
    dim_term: bool = True

    def __post_init__(self) -> None:
        check_choice(self, "form", ("truncated", "full"))
        check_bool(self, "log_det")
        check_bool(self, "dim_term")

    def make_hypotheses(self) -> None:
        """One hypothesis: the best assignment of every scan."""
        return None

    def assign(self, pairs: ScanPairs, params: AssociationParams, k: int = 1) -> list[Assignment]:
        """The k best joint hypotheses of the scan, best first, by -2 ln P(theta)
        (eq_joint_association_probability); k = 1 with the truncated form is solved per
        connected component of the gated pairs, larger k by Murty on the truncated matrix.
        Raises InputError when no hypothesis is possible."""
        miss = neg2_log(1.0 - params.p_d)
        if pairs.log_false is not None or pairs.log_new is not None:
            # each detection's own beta_FD (from its score) and beta_NT (from a birth model)
            if not (k == 1 and self.form == "truncated" and math.isfinite(miss)):
                key = "score_model" if pairs.log_false is not None else "birth_model"
                raise InputError(
                    f"per-detection densities (a {key.replace('_', ' ')}) need k = 1, the"
                    " truncated form and p_d < 1",
                    key,
                )
            return [_best_with_scores(pairs, params, miss, self.log_det, self.dim_term)]
        if k == 1 and self.form == "truncated" and math.isfinite(miss):
            return [self._best(pairs, params, miss)]
        e = assoll_entries(pairs, params, self.log_det, self.dim_term)
        form: MatrixForm = self.form if k == 1 else "truncated"
        ranked = ranked_hypotheses(e, k, form)
        if not ranked:
            raise no_hypothesis_error(e)
        return [Assignment(labels, cost) for cost, labels in ranked]

    def _best(self, pairs: ScanPairs, params: AssociationParams, miss: float) -> Assignment:
        """The best hypothesis of the truncated matrix, solved per connected component of the
        gated pairs (:func:`~tracker.association.sparse_assignment.assign_by_component`): track
        entries d2_AssoLL - (-2 ln(1 - P_D)), an unassigned detection the cheaper of false and
        new (false on a tie, as the dense solver's first column). Its cost is the full
        matrix's -2 ln P(theta), as for the other forms."""
        false, new = neg2_log(params.beta_fd), neg2_log(params.beta_nt)
        either = min(false, new)
        if not math.isfinite(either) and pairs.n_dets:
            # a detection in no gate has no possible label: the general path says why
            e = assoll_entries(pairs, params, self.log_det, self.dim_term)
            ranked = ranked_hypotheses(e, 1, "truncated")
            if not ranked:
                raise no_hypothesis_error(e)
            return Assignment(ranked[0][1], ranked[0][0])
        label = FALSE_TRACK if false <= new else NEW_TRACK
        if pairs.size == 0:  # nothing to assign (the tentative tracks of a scan, mostly)
            cost = (pairs.n_dets * either if pairs.n_dets else 0.0) + pairs.n_tracks * miss
            return Assignment(np.full(pairs.n_dets, label, np.intp), cost)
        hit = pair_costs(pairs, params.p_d, self.log_det, self.dim_term)
        unassigned = np.full(pairs.n_dets, either)
        det_track, edge = assigned_pairs_by_component(
            pairs.n_dets, pairs.n_tracks, pairs.det, pairs.track, hit - miss, unassigned
        )
        det_track[det_track < 0] = label
        n_hit = int(np.count_nonzero(det_track >= 0))
        cost = (
            math.fsum(hit[edge[edge >= 0]].tolist())
            + ((pairs.n_dets - n_hit) * either if pairs.n_dets > n_hit else 0.0)
            + (pairs.n_tracks - n_hit) * miss
        )
        return Assignment(det_track, cost)


def _best_with_scores(
    pairs: ScanPairs, params: AssociationParams, miss: float, log_det: bool, dim_term: bool
) -> Assignment:
    """:meth:`GnnAssoLL._best` with each detection's own false cost -2 ln beta_FD,j
    (:meth:`ScanPairs.false_costs`, tracker.lifecycle.confidence) and new-track cost
    -2 ln beta_NT,j (:meth:`ScanPairs.new_costs`, tracker.lifecycle.birth; -2 ln beta_NT
    without a birth model): an unassigned detection costs the cheaper of the two and is
    labelled by it."""
    false = pairs.false_costs(params.beta_fd)
    new = neg2_log(params.beta_nt) if pairs.log_new is None else pairs.new_costs(params.beta_nt)
    either = np.minimum(false, new)
    # (a finite sum: every cost finite, the test of each only when it is not; the costs are
    # finite or +inf, whose sum neither overflows from finite terms nor warns)
    if not math.isfinite(np.add.reduce(either)) and not np.isfinite(either).all():
        j = int(np.argmax(~np.isfinite(either)))
        raise InputError(
            f"detection {j} can be neither false nor new (beta_fd = beta_nt = 0)", "beta_fd"
        )
    labels = np.where(false <= new, _FALSE_LABEL, _NEW_LABEL)
    if pairs.size == 0:
        return Assignment(labels, math.fsum(either.tolist()) + pairs.n_tracks * miss)
    hit = pair_costs(pairs, params.p_d, log_det, dim_term)
    if pairs.size <= FEW_PAIRS:
        return _few_best_with_scores(pairs, hit, miss, either, labels)
    det_track, edge = assigned_pairs_by_component(
        pairs.n_dets, pairs.n_tracks, pairs.det, pairs.track, hit - miss, either
    )
    free = det_track < 0
    det_track[free] = labels[free]
    taken = edge[edge >= 0]
    cost = (
        math.fsum(hit[taken].tolist())
        + math.fsum(either[free].tolist())
        + (pairs.n_tracks - taken.size) * miss
    )
    return Assignment(det_track, cost)


def _few_best_with_scores(
    pairs: ScanPairs,
    hit: NDArray[np.float64],
    miss: float,
    either: NDArray[np.float64],
    labels: NDArray[np.intp],
) -> Assignment:
    """:func:`_best_with_scores` of at most :data:`FEW_PAIRS` pairs from its pairs' track
    entries ``hit``, each detection's unassigned cost ``either`` and label ``labels``: the
    same assignment and cost, the bookkeeping in Python scalars
    (:func:`~tracker.association.sparse_assignment.few_pairs_assignment`)."""
    out, edge = few_pairs_assignment(
        pairs.n_dets, pairs.n_tracks, pairs.det, pairs.track, hit - miss, either
    )
    hit_l, either_l, label_l = hit.tolist(), either.tolist(), labels.tolist()
    taken = [e for e in edge if e >= 0]
    free = [j for j, t in enumerate(out) if t < 0]
    det_track = [label_l[j] if t < 0 else t for j, t in enumerate(out)]
    cost = (
        math.fsum([hit_l[e] for e in taken])
        + math.fsum([either_l[j] for j in free])
        + (pairs.n_tracks - len(taken)) * miss
    )
    return Assignment(np.array(det_track, np.intp), cost)
