"""Geodetic coordinates (WGS84 latitude, longitude, height) to a local east-north-up frame and
back, vectorised over numpy arrays.

The conversions are written here in closed form rather than taken from pymap3d or pyproj: they
are a few lines of numpy, so the package gains no runtime dependency (pyproj would also bring
the PROJ binaries) and this module can sit low in the package with :mod:`tracker.pose`;
the tests check them against pymap3d (to 1e-9 m) where it is installed.

- geodetic -> ECEF: x = (N + h) cos(phi) cos(lam), y = (N + h) cos(phi) sin(lam),
  z = (N b^2 / a^2 + h) sin(phi), with the prime-vertical radius N = a^2 / sqrt(a^2 cos^2 phi +
  b^2 sin^2 phi) (e.g. Hofmann-Wellenhof, Lichtenegger, Wasle, *GNSS*, 2008, eq. 2.12;
  written in pymap3d's order of operations, so that the two agree to the last bits).
- ECEF -> ENU: the difference to the origin's ECEF position rotated by the origin's latitude
  and longitude (ibid., eq. 2.18); ENU -> ECEF its transpose.
- ECEF -> geodetic: Heikkinen's closed form (M. Heikkinen, "Geschlossene Formeln zur Berechnung
  räumlicher geodätischer Koordinaten aus rechtwinkligen Koordinaten", Z. Vermess. 107, 1982;
  J. Zhu, "Exact conversion of Earth-centered, Earth-fixed coordinates to geodetic
  coordinates", J. Guidance 16(2), 1993), without iteration; exact to rounding (well below a
  micrometre) for heights from -100 km to 1000 km.

Latitude and longitude are in degrees, heights and ENU coordinates in metres. The ENU frame of
an origin (lat0, lon0, h0) has x east, y north and z up along the ellipsoid normal at the
origin; ``up`` is the height above the tangent plane, not the height above the ellipsoid (they
differ by about d^2 / (2 R): 780 m at 100 km from the origin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tracker.errors import InputError

__all__ = [
    "WGS84_A",
    "WGS84_B",
    "CENTRES",
    "LocalFrame",
    "centre_of",
    "ecef_to_geodetic",
    "geodetic_to_ecef",
]

#: WGS84 semi-major axis a [m] (NIMA TR8350.2).
WGS84_A = 6378137.0
#: WGS84 semi-minor axis b [m], from a and the flattening 1 / 298.257223563.
WGS84_B = 6356752.31424518
_E2 = (WGS84_A**2 - WGS84_B**2) / WGS84_A**2  # first eccentricity squared
_EP2 = (WGS84_A**2 - WGS84_B**2) / WGS84_B**2  # second eccentricity squared


def _checked(
    lat: ArrayLike, lon: ArrayLike, alt: ArrayLike, where: str
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Latitude, longitude and height as float arrays broadcast to one shape; InputError for
    a value that is not finite or a latitude outside [-90, 90], a longitude outside
    [-180, 180] (naming the first such index)."""
    try:
        la, lo, h = np.broadcast_arrays(
            np.asarray(lat, dtype=float), np.asarray(lon, dtype=float), np.asarray(alt, dtype=float)
        )
    except ValueError as e:
        raise InputError(f"latitude, longitude and altitude do not broadcast: {e}", where) from None
    for name, a, bound in (("latitude", la, 90.0), ("longitude", lo, 180.0), ("altitude", h, None)):
        bad = ~np.isfinite(a) if bound is None else ~(np.abs(a) <= bound)
        if bad.any():
            i = tuple(int(k) for k in np.argwhere(bad)[0])
            rule = "finite" if bound is None else f"in [-{bound:g}, {bound:g}]"
            index = f" at index {i[0] if len(i) == 1 else i}" if a.ndim else ""
            raise InputError(f"{name} {a[i]}{index} is not {rule}", where)
    return la, lo, h


def geodetic_to_ecef(lat: ArrayLike, lon: ArrayLike, alt: ArrayLike = 0.0) -> NDArray[np.float64]:
    """Earth-centred, Earth-fixed x, y, z [m] (shape (..., 3)) of WGS84 latitude and longitude
    [deg] and height above the ellipsoid [m] (broadcast to one shape)."""
    la, lo, h = _checked(lat, lon, alt, "geodetic_to_ecef")
    return _to_ecef(la, lo, h)


def _to_ecef(
    lat: NDArray[np.float64], lon: NDArray[np.float64], alt: NDArray[np.float64]
) -> NDArray[np.float64]:
    phi = np.radians(lat)
    lam = np.radians(lon)
    n = WGS84_A**2 / np.hypot(WGS84_A * np.cos(phi), WGS84_B * np.sin(phi))
    x = (n + alt) * np.cos(phi) * np.cos(lam)
    y = (n + alt) * np.cos(phi) * np.sin(lam)
    z = (n * (WGS84_B / WGS84_A) ** 2 + alt) * np.sin(phi)
    return np.stack([x, y, z], axis=-1)


def ecef_to_geodetic(
    xyz: ArrayLike,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """WGS84 latitude, longitude [deg] and height [m] of ECEF positions ``xyz`` (..., 3) [m]
    (Heikkinen's closed form, see the module docstring). Defined everywhere except within
    about 43 km of the Earth's centre."""
    p3 = np.asarray(xyz, dtype=float)
    if p3.shape[-1:] != (3,):
        raise InputError(f"ECEF positions need shape (..., 3), got {p3.shape}", "xyz")
    if not np.isfinite(p3).all():
        raise InputError("ECEF positions must be finite", "xyz")
    x, y, z = p3[..., 0], p3[..., 1], p3[..., 2]
    a, b, e2 = WGS84_A, WGS84_B, _E2
    p = np.hypot(x, y)
    z2 = z * z
    f = 54.0 * b * b * z2
    g = p * p + (1.0 - e2) * z2 - e2 * (a * a - b * b)
    c = e2 * e2 * f * p * p / (g * g * g)
    s = np.cbrt(1.0 + c + np.sqrt(c * c + 2.0 * c))
    k = s + 1.0 + 1.0 / s
    big_p = f / (3.0 * k * k * g * g)
    q = np.sqrt(1.0 + 2.0 * e2 * e2 * big_p)
    r0 = -big_p * e2 * p / (1.0 + q) + np.sqrt(
        0.5 * a * a * (1.0 + 1.0 / q)
        - big_p * (1.0 - e2) * z2 / (q * (1.0 + q))
        - 0.5 * big_p * p * p
    )
    pe = p - e2 * r0
    u = np.hypot(pe, z)
    v = np.sqrt(pe * pe + (1.0 - e2) * z2)
    z0 = b * b * z / (a * v)
    alt = u * (1.0 - b * b / (a * v))
    lat = np.degrees(np.arctan2(z + _EP2 * z0, p))
    lon = np.degrees(np.arctan2(y, x))
    return lat, lon, alt


def _rotation(lat0: float, lon0: float) -> NDArray[np.float64]:
    """Rows east, north, up of the origin in ECEF axes."""
    phi, lam = np.radians(lat0), np.radians(lon0)
    sp, cp, sl, cl = np.sin(phi), np.cos(phi), np.sin(lam), np.cos(lam)
    return np.array([[-sl, cl, 0.0], [-sp * cl, -sp * sl, cp], [cp * cl, cp * sl, sp]])


#: The choices of ``centre`` in :func:`centre_of`.
CENTRES = ("median", "extent")


def centre_of(lat: ArrayLike, lon: ArrayLike, centre: str = "median") -> tuple[float, float]:
    """The centre (latitude, longitude) of a data set's positions.

    ``"extent"``: the middle of the latitudes' range and the middle of the shortest arc of
    longitude that holds every longitude (a data set across the antimeridian, 179 deg to
    -179 deg, is centred at -180 deg, not at 0 deg). ``"median"`` (the default): the medians
    of the latitudes and of the longitudes (measured from the middle of that arc), which one
    stray report (a corrupt position thousands of km away) does not move.
    """
    if centre not in CENTRES:
        raise InputError(f"{centre!r} is not one of {', '.join(CENTRES)}", "centre")
    la, lo, _ = _checked(lat, lon, 0.0, "centre_of")
    la, lo = la.reshape(-1), lo.reshape(-1)
    if la.size == 0:
        raise InputError("no positions to take the centre of", "centre_of")
    s = np.unique(np.mod(lo, 360.0))
    gaps = np.diff(np.append(s, s[0] + 360.0))  # gap after each longitude, the last wraps
    j = int(np.argmax(gaps))  # the arc is the circle minus the largest gap
    start, width = s[(j + 1) % s.size], 360.0 - float(gaps[j])
    middle = float(np.mod(start + 0.5 * width + 180.0, 360.0) - 180.0)
    if centre == "extent":
        return 0.5 * (float(la.min()) + float(la.max())), middle
    offset = np.mod(lo - middle + 180.0, 360.0) - 180.0
    lon0 = float(np.mod(middle + float(np.median(offset)) + 180.0, 360.0) - 180.0)
    return float(np.median(la)), lon0


@dataclass(frozen=True)
class LocalFrame:
    """A local east-north-up frame at the origin ``lat0``, ``lon0`` [deg], ``alt0`` [m above
    the WGS84 ellipsoid]: :meth:`to_enu` and :meth:`to_geodetic` convert positions (any number,
    as arrays) between the two."""

    lat0: float
    lon0: float
    alt0: float = 0.0

    def __post_init__(self) -> None:
        la, lo, h = _checked(self.lat0, self.lon0, self.alt0, "LocalFrame")
        object.__setattr__(self, "lat0", float(la))
        object.__setattr__(self, "lon0", float(lo))
        object.__setattr__(self, "alt0", float(h))

    @classmethod
    def centred(
        cls, lat: ArrayLike, lon: ArrayLike, alt0: float = 0.0, centre: str = "median"
    ) -> LocalFrame:
        """The frame at the centre of the data (:func:`centre_of`: ``"median"`` or
        ``"extent"``), at height ``alt0`` (default 0: the ellipsoid, so that ``up`` near the
        origin is the height)."""
        lat0, lon0 = centre_of(lat, lon, centre)
        return cls(lat0, lon0, alt0)

    @property
    def rotation(self) -> NDArray[np.float64]:
        """(3, 3): the rows are east, north and up of the origin in ECEF axes."""
        return _rotation(self.lat0, self.lon0)

    @property
    def origin_ecef(self) -> NDArray[np.float64]:
        """(3,): the origin's ECEF position [m]."""
        return _to_ecef(np.array(self.lat0), np.array(self.lon0), np.array(self.alt0))

    def to_enu(self, lat: ArrayLike, lon: ArrayLike, alt: ArrayLike = 0.0) -> NDArray[np.float64]:
        """East, north, up [m] (shape (..., 3)) of latitude, longitude [deg] and height [m]
        (broadcast to one shape; a missing height is 0)."""
        la, lo, h = _checked(lat, lon, alt, "LocalFrame.to_enu")
        d = _to_ecef(la, lo, h) - self.origin_ecef
        u, v, w = d[..., 0], d[..., 1], d[..., 2]
        phi, lam = np.radians(self.lat0), np.radians(self.lon0)
        t = np.cos(lam) * u + np.sin(lam) * v
        east = -np.sin(lam) * u + np.cos(lam) * v
        up = np.cos(phi) * t + np.sin(phi) * w
        north = -np.sin(phi) * t + np.cos(phi) * w
        return np.stack([east, north, up], axis=-1)

    def velocity_to_enu(
        self, lat: ArrayLike, lon: ArrayLike, velocity: ArrayLike
    ) -> NDArray[np.float64]:
        """Vectors ``velocity`` (..., 3) [east, north, up at the point ``lat``, ``lon``, deg] in
        this frame's east, north, up axes (..., 3): a velocity over ground such as a report's
        speed and course, which are relative to the local north where the report was made. The
        two frames differ by a rotation (the meridians converge: about 0.2 deg per 20 km of
        longitude at 50 deg latitude); the result has the same length. Heights play no part."""
        la, lo, _ = _checked(lat, lon, 0.0, "LocalFrame.velocity_to_enu")
        v = np.asarray(velocity, dtype=float)
        if v.shape[-1:] != (3,):
            raise InputError(f"velocities need shape (..., 3), got {v.shape}", "velocity")
        phi, lam = np.radians(la), np.radians(lo)
        sp, cp, sl, cl = np.sin(phi), np.cos(phi), np.sin(lam), np.cos(lam)
        e, n, u = v[..., 0], v[..., 1], v[..., 2]
        # ECEF components: east (-sl, cl, 0), north (-sp cl, -sp sl, cp), up (cp cl, cp sl, sp)
        ecef = np.stack(
            [
                -sl * e - sp * cl * n + cp * cl * u,
                cl * e - sp * sl * n + cp * sl * u,
                cp * n + sp * u,
            ],
            axis=-1,
        )
        return ecef @ self.rotation.T

    def to_ecef(self, enu: ArrayLike) -> NDArray[np.float64]:
        """ECEF positions [m] (..., 3) of ENU positions ``enu`` (..., 3) [m]."""
        e = np.asarray(enu, dtype=float)
        if e.shape[-1:] != (3,):
            raise InputError(f"ENU positions need shape (..., 3), got {e.shape}", "enu")
        if not np.isfinite(e).all():
            raise InputError("ENU positions must be finite", "enu")
        return e @ self.rotation + self.origin_ecef

    def to_geodetic(
        self, enu: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Latitude, longitude [deg] and height [m] of ENU positions ``enu`` (..., 3) [m]; an
        (..., 2) array is east, north at up = 0."""
        e = np.asarray(enu, dtype=float)
        if e.shape[-1:] == (2,):
            e = np.concatenate([e, np.zeros(e.shape[:-1] + (1,))], axis=-1)
        return ecef_to_geodetic(self.to_ecef(e))
