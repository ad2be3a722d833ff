"""The JPDA marginals of a scan (:class:`JpdaMarginals`) and the arrays they are written into
cluster kind by cluster kind (:class:`MarginalArrays`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tracker.errors import InputError


@dataclass(frozen=True)
class JpdaMarginals:
    """Marginal association probabilities of a scan, in coordinate form.

    pair : float array (M,)
        beta_ij = P(detection ``det[e]`` belongs to track ``track[e]``) for input pair ``e``.
    miss : float array (N_T,)
        beta_i0 = P(track i is missed).
    none : float array (N_D,)
        P(detection j belongs to no track): false or a new target.
    track_cluster, det_cluster : int arrays (N_T,), (N_D,)
        The cluster (connected component of the gating graph) of every track and detection.
    log_norm : float array (n_clusters,)
        ln of the summed weight of the cluster's joint hypotheses that the marginals come from
        (all of them for an exact cluster, the k best otherwise), with the unnormalised weight
        of eq_joint_association_probability (:mod:`tracker.association.jpda`, V_z = 1).
        ``-inf`` marks a cluster without any possible hypothesis; its marginals are NaN.
    exact : bool array (n_clusters,)
        Whether the cluster's marginals are exact (False: from the k best hypotheses).
    width : int array (n_clusters,)
        The size of the cluster for the exact method: its number of column slots W (the
        largest number of columns in use at once; 0 for a cluster without a pair). The exact
        method costs O(R 2^W W); clusters with W > ``exact_max`` use the k best.
    """

    pair: NDArray[np.float64]
    miss: NDArray[np.float64]
    none: NDArray[np.float64]
    track_cluster: NDArray[np.intp]
    det_cluster: NDArray[np.intp]
    log_norm: NDArray[np.float64]
    exact: NDArray[np.bool_]
    width: NDArray[np.intp]

    @property
    def possible(self) -> NDArray[np.bool_]:
        """Per cluster: whether it has a joint hypothesis of non-zero probability."""
        return np.isfinite(self.log_norm)

    def check_possible(self) -> None:
        """Raise :class:`~tracker.errors.InputError` if a cluster has no possible hypothesis."""
        bad = np.flatnonzero(~self.possible)
        if bad.size:
            c = int(bad[0])
            n_t = int(np.count_nonzero(self.track_cluster == c))
            n_d = int(np.count_nonzero(self.det_cluster == c))
            raise InputError(
                f"a cluster of {n_t} tracks and {n_d} detections has no joint hypothesis of "
                "non-zero probability (p_d = 1 needs a detection for every track; "
                "beta_fd + beta_nt = 0 needs a track for every detection)",
                "p_d",
            )


@dataclass(frozen=True, eq=False)
class MarginalArrays:
    """The marginals of a scan being written, one kind of cluster after the other: ``pair`` per
    input pair, ``miss`` per track, ``none`` per detection, ``log_norm`` and ``exact`` per
    cluster (the fields of :class:`JpdaMarginals`). The arrays are filled in place."""

    pair: NDArray[np.float64]
    miss: NDArray[np.float64]
    none: NDArray[np.float64]
    log_norm: NDArray[np.float64]
    exact: NDArray[np.bool_]

    @classmethod
    def empty(cls, n_pairs: int, n_tracks: int, n_dets: int, n_clusters: int) -> MarginalArrays:
        """Pairs 0, every cluster exact, the rest to be written."""
        return cls(
            np.zeros(n_pairs),
            np.empty(n_tracks),
            np.empty(n_dets),
            np.empty(n_clusters),
            np.ones(n_clusters, bool),
        )
