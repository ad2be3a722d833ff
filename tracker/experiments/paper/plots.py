"""The paper's three figures that the .tex leaves empty, drawn with matplotlib (extra ``[plot]``).

* ``fig_Stealing_Measurements``: one track, a close precise measurement and a far uncertain one,
  with error ellipses and both distances of each pair;
* ``fig_Association_simulation``: a sample N = 30 scenario (steady state, H1) with the error
  ellipses of measurements and predicted tracks;
* ``fig_Maha_and_innovation``: 1-D d2_Maha and d2_AssoLL as functions of the sum of variances
  at dz = 0.7 m.

matplotlib is imported lazily, with the Agg canvas (no display, no global backend change);
without it :func:`draw_all` raises :class:`InputError`.
"""

from __future__ import annotations

import math
import os
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tracker.association.distances import asso_ll_sq, mahalanobis_sq, pair_distances
from tracker.errors import InputError
from tracker.experiments.paper.draws import draw_scenarios
from tracker.experiments.paper.settings import PaperSettings
from tracker.filters.measurement import H1
from tracker.filters.steady_state import steady_state_prediction_cov
from tracker.lazy import linear_sum_assignment
from tracker.linalg import LOG_2PI
from tracker.simulation.covariance import rotated_diagonal

#: Error ellipses are drawn at this Mahalanobis radius (1 sigma).
ELLIPSE_SIGMA = 1.0


def _matplotlib() -> tuple[Any, Any, Any, Any]:
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.patches import Ellipse, Rectangle
    except ImportError:
        raise InputError(
            "matplotlib is not installed; install the plot extra: pip install 'tracker[plot]'"
        ) from None
    return Figure, FigureCanvasAgg, Ellipse, Rectangle


def _ellipse(Ellipse: Any, mean: NDArray, cov: NDArray, k: float = ELLIPSE_SIGMA, **kw: Any):
    w, v = np.linalg.eigh(cov)
    angle = math.degrees(math.atan2(v[1, 1], v[0, 1]))
    return Ellipse(
        xy=mean, width=2 * k * math.sqrt(w[1]), height=2 * k * math.sqrt(w[0]), angle=angle, **kw
    )


def _save(fig: Any, canvas_cls: Any, path: str) -> str:
    canvas_cls(fig)
    fig.savefig(path, dpi=130)
    return path


def plot_stealing(path: str) -> str:
    """fig_Stealing_Measurements: the uncertain far measurement wins under d2_Maha only."""
    Figure, Canvas, Ellipse, Rectangle = _matplotlib()
    track = np.array([0.0, 0.0])
    P = np.array([[1.0, 0.0], [0.0, 1.0]])
    z1, R1 = np.array([1.6, 0.6]), np.array([[0.3, 0.0], [0.0, 0.3]])
    z2 = np.array([5.0, 3.0])
    R2, _ = rotated_diagonal(np.array([40.0, 12.0]), np.array(math.radians(30.0)))
    fig = Figure(figsize=(7.0, 5.2))
    ax = fig.add_subplot(1, 1, 1)
    ax.add_patch(_ellipse(Ellipse, track, P, fc="tab:blue", alpha=0.25, ec="tab:blue", lw=1.5))
    ax.plot(*track, "o", color="tab:blue", ms=7, label="predicted track $H\\hat\\xi^-$, $HP^-H^T$")
    for k, (z, R, color) in enumerate(((z1, R1, "tab:green"), (z2, R2, "tab:red")), start=1):
        S = P + R
        maha = float(mahalanobis_sq(z - track, S))
        asso = float(asso_ll_sq(z - track, S))
        ax.add_patch(_ellipse(Ellipse, z, R, fc=color, alpha=0.18, ec=color, lw=1.5))
        ax.plot(*z, "s", color=color, ms=7, label=f"measurement {k}, $R_{k}$")
        ax.plot([track[0], z[0]], [track[1], z[1]], "--", color=color, lw=1)
        mid = 0.5 * (track + z)
        ax.annotate(
            f"meas. {k}:\n$d^2_{{Maha}}$ = {maha:.2f}\n$d^2_{{Asso-LL}}$ = {asso:.2f}",
            xy=mid,
            xytext=(mid[0] + (0.9 if k == 1 else -4.6), mid[1] + (-2.2 if k == 1 else 1.6)),
            fontsize=10,
            color=color,
            arrowprops={"arrowstyle": "->", "color": color, "lw": 0.8},
        )
    ax.set_aspect("equal")
    ax.set_xlim(-5.5, 12)
    ax.set_ylim(-5.0, 9.0)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=9)
    ax.set_title(
        "Stealing: measurement 2 is nearer in $d^2_{Maha}$, measurement 1 in $d^2_{Asso-LL}$\n"
        "(1-sigma error ellipses; S = $HP^-H^T$ + R; $d^2_{Asso-LL}$ includes 2 ln 2$\\pi$)",
        fontsize=10,
    )
    fig.tight_layout()
    return _save(fig, Canvas, path)


def plot_association_sample(
    path: str, settings: PaperSettings | None = None, n_tracks: int = 30, seed: int = 7
) -> str:
    """fig_Association_simulation: error ellipses of one N = 30 scenario (steady state, H1)."""
    Figure, Canvas, Ellipse, Rectangle = _matplotlib()
    settings = replace(settings or PaperSettings(), seed=seed)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0, 0)))
    draw = draw_scenarios(rng, settings, 1, n_tracks)
    H = H1.H
    P = steady_state_prediction_cov(settings.dt, draw.V, draw.R, H)[0]
    truth = draw.truth[0]
    x_pred = truth + np.einsum("...ij,...j->...i", np.linalg.cholesky(P), draw.e_state[0])
    z = truth @ H.T + np.einsum("...ij,...j->...i", np.linalg.cholesky(draw.R[0]), draw.e_meas[0])
    zp = x_pred @ H.T
    A = H @ P @ H.T
    R = draw.R[0]
    maha, asso = pair_distances(zp[None], A[None], z[None], R[None])
    correct = {}
    cols = {}
    for name, mat in (("Maha", maha[0]), ("Asso-LL", asso[0])):
        _, c = linear_sum_assignment(mat)
        cols[name] = c
        correct[name] = int(np.count_nonzero(c == np.arange(n_tracks)))
    fig = Figure(figsize=(8.0, 8.0))
    ax = fig.add_subplot(1, 1, 1)
    for i in range(n_tracks):
        ax.add_patch(_ellipse(Ellipse, zp[i], A[i], fc="tab:blue", alpha=0.15, ec="tab:blue"))
        ax.add_patch(_ellipse(Ellipse, z[i], R[i], fc="none", ec="tab:orange", lw=1.3))
        ax.plot([zp[i, 0], z[i, 0]], [zp[i, 1], z[i, 1]], "-", color="0.5", lw=0.7)
        j = cols["Asso-LL"][i]
        if j != i:
            ax.plot([zp[i, 0], z[j, 0]], [zp[i, 1], z[j, 1]], ":", color="tab:red", lw=1.4)
    ax.plot(zp[:, 0], zp[:, 1], ".", color="tab:blue", label="predicted track $H\\hat\\xi_i^-$")
    ax.plot(z[:, 0], z[:, 1], "x", color="tab:orange", ms=5, label="measurement $z_j$")
    ax.plot([], [], "-", color="0.5", lw=0.7, label="true pair (i, i)")
    ax.plot([], [], ":", color="tab:red", lw=1.4, label="wrong assignment by $d^2_{Asso-LL}$")
    w = settings.pos_half_width
    ax.add_patch(Rectangle((-w, -w), 2 * w, 2 * w, fill=False, ec="0.3", ls="--", lw=0.8))
    ax.set_aspect("equal")
    ax.set_xlim(-w - 8, w + 8)
    ax.set_ylim(-w - 8, w + 8)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    ax.set_title(
        f"Sample scenario, N = {n_tracks}, steady state, $H_1$ (1-sigma ellipses: tracks "
        f"$HP^-H^T$ filled, measurements R open)\ncorrect assignments: "
        f"$d^2_{{Maha}}$ {correct['Maha']}/{n_tracks}, "
        f"$d^2_{{Asso-LL}}$ {correct['Asso-LL']}/{n_tracks}",
        fontsize=9,
    )
    fig.tight_layout()
    return _save(fig, Canvas, path)


def plot_maha_and_innovation(path: str, dz: float = 0.7) -> str:
    """fig_Maha_and_innovation: 1-D distances versus the sum of variances P + R at fixed dz."""
    Figure, Canvas, _, _ = _matplotlib()
    var = np.linspace(0.02, 4.0, 800)
    dzv = np.full((var.size, 1), dz)
    S = var[:, None, None]
    maha = mahalanobis_sq(dzv, S)
    asso = asso_ll_sq(dzv, S)
    fig = Figure(figsize=(7.0, 4.6))
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(var, maha, color="tab:blue", lw=2, label="$d^2_{Maha} = dz^2/\\sigma^2$")
    ax.plot(
        var,
        asso,
        color="tab:red",
        lw=2,
        label="$d^2_{Asso-LL} = dz^2/\\sigma^2 + \\ln\\sigma^2 + \\ln 2\\pi$",
    )
    ax.plot(
        var, asso - LOG_2PI, color="tab:red", lw=1, ls="--", label="$d^2_{Asso-LL} - \\ln 2\\pi$"
    )
    vmin = dz * dz
    ax.axvline(vmin, color="0.4", lw=0.8, ls=":")
    ax.annotate(
        f"minimum of $d^2_{{Asso-LL}}$ at $\\sigma^2 = dz^2$ = {vmin:.2f} m$^2$",
        xy=(vmin, 1.0 + math.log(vmin) + LOG_2PI),
        xytext=(1.0, 5.2),
        fontsize=9,
        arrowprops={"arrowstyle": "->", "lw": 0.8},
    )
    ax.set_ylim(-1.5, 8.0)
    ax.set_xlim(0.0, var[-1])
    ax.set_xlabel("sum of variances $\\sigma^2 = HP^-H^T + R$ [m$^2$]")
    ax.set_ylabel("distance")
    ax.set_title(
        f"1-D distances at dz = {dz} m: $d^2_{{Maha}}$ keeps falling as the variance grows,\n"
        "$d^2_{Asso-LL}$ penalises large variances (no stealing by uncertain partners)",
        fontsize=10,
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=9, loc="upper right")
    fig.tight_layout()
    return _save(fig, Canvas, path)


def draw_all(directory: str, settings: PaperSettings | None = None) -> list[str]:
    """Draw the three figures as PNGs into ``directory`` (created if missing)."""
    _matplotlib()
    if os.path.exists(directory) and not os.path.isdir(directory):
        raise InputError(f"not a directory: {directory}", where="directory")
    os.makedirs(directory, exist_ok=True)
    return [
        plot_stealing(os.path.join(directory, "fig_Stealing_Measurements.png")),
        plot_association_sample(
            os.path.join(directory, "fig_Association_simulation.png"), settings
        ),
        plot_maha_and_innovation(os.path.join(directory, "fig_Maha_and_innovation.png")),
    ]
