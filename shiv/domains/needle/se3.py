"""Lie-group maths of SE(3) with numpy only: the exp and log maps of rigid motions.

The needle-insertion domain (paper Sec. VI-A.3) acts on a 4x4 pose P with controls in
the Lie algebra se(3). A twist is the 6-vector ``xi = (v, w)``: ``v`` the translational
part (centimetres) first, ``w`` the rotation vector (radians) last. Both maps are
numerically safe near zero rotation (Taylor series of the coefficients) and near a half
turn (the rotation axis is then read off the symmetric part of R, not the vanishing
antisymmetric one).
"""

from __future__ import annotations

import numpy as np

_SMALL_ANGLE = 1e-2
_NEAR_PI = np.pi / 2


def hat(w: np.ndarray) -> np.ndarray:
    """The skew-symmetric matrix [w]_x with [w]_x a = w x a."""
    wx, wy, wz = np.asarray(w, dtype=float)
    return np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])


def vee(m: np.ndarray) -> np.ndarray:
    """Inverse of :func:`hat`: the vector of a skew-symmetric 3x3 matrix."""
    return np.array([m[2, 1], m[0, 2], m[1, 0]])


def _rodrigues_coefficients(theta: float) -> tuple[float, float, float]:
    """A = sin t / t, B = (1 - cos t) / t^2, C = (t - sin t) / t^3, safe at t -> 0."""
    if theta < _SMALL_ANGLE:
        t2 = theta * theta
        a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0
        b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
        c = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0
        return a, b, c
    s, co = np.sin(theta), np.cos(theta)
    return s / theta, (1.0 - co) / theta**2, (theta - s) / theta**3


def so3_exp(w: np.ndarray) -> np.ndarray:
    """Rotation matrix exp([w]_x) (Rodrigues' formula)."""
    w = np.asarray(w, dtype=float)
    a, b, _ = _rodrigues_coefficients(float(np.linalg.norm(w)))
    wx = hat(w)
    return np.eye(3) + a * wx + b * (wx @ wx)


def so3_log(r: np.ndarray) -> np.ndarray:
    """Rotation vector w with exp([w]_x) = r and |w| in [0, pi].

    The angle comes from atan2 of the sine (antisymmetric part) and cosine (trace), which is
    accurate at every angle. Beyond pi/2 the axis is taken from the symmetric part
    ww^T = ((R + R^T)/2 - I) / B + t^2 I, whose sign is fixed by the antisymmetric part.
    """
    r = np.asarray(r, dtype=float)
    anti = vee(r - r.T) / 2.0
    sin_t = float(np.linalg.norm(anti))
    cos_t = (float(np.trace(r)) - 1.0) / 2.0
    theta = float(np.arctan2(sin_t, cos_t))
    a, b, _ = _rodrigues_coefficients(theta)
    if theta < _NEAR_PI:
        return anti / a
    wwt = ((r + r.T) / 2.0 - np.eye(3)) / b + theta * theta * np.eye(3)
    k = int(np.argmax(np.diag(wwt)))
    w = wwt[:, k] / np.sqrt(max(wwt[k, k], np.finfo(float).tiny))
    w *= theta / np.linalg.norm(w)
    if float(np.dot(w, anti)) < 0.0:
        w = -w
    return w


def _left_jacobian(w: np.ndarray) -> np.ndarray:
    """V(w) = I + B [w]_x + C [w]_x^2: maps v to the translation of exp((v, w))."""
    _, b, c = _rodrigues_coefficients(float(np.linalg.norm(w)))
    wx = hat(w)
    return np.eye(3) + b * wx + c * (wx @ wx)


def exp(xi: np.ndarray) -> np.ndarray:
    """The rigid motion exp(xi) in SE(3) (4x4) of a twist xi = (v, w) in se(3)."""
    xi = np.asarray(xi, dtype=float)
    if xi.shape != (6,):
        raise ValueError(f"xi must be a twist of shape (6,), got shape {xi.shape}")
    v, w = xi[:3], xi[3:]
    out = np.eye(4)
    out[:3, :3] = so3_exp(w)
    out[:3, 3] = _left_jacobian(w) @ v
    return out


def log(p: np.ndarray) -> np.ndarray:
    """The twist xi = (v, w), |w| <= pi, with exp(xi) = p, for a 4x4 rigid motion p."""
    p = np.asarray(p, dtype=float)
    if p.shape != (4, 4):
        raise ValueError(f"p must be a 4x4 pose, got shape {p.shape}")
    w = so3_log(p[:3, :3])
    v = np.linalg.solve(_left_jacobian(w), p[:3, 3])
    return np.concatenate([v, w])


def inverse(p: np.ndarray) -> np.ndarray:
    """Inverse of a rigid motion: (R, t)^-1 = (R^T, -R^T t)."""
    out = np.eye(4)
    out[:3, :3] = p[:3, :3].T
    out[:3, 3] = -p[:3, :3].T @ p[:3, 3]
    return out


def project(p: np.ndarray) -> np.ndarray:
    """The nearest proper rigid motion to p (rotation block re-orthonormalised by SVD).

    Used after each simulation step so that round-off never drifts P out of SE(3).
    """
    u, _, vt = np.linalg.svd(p[:3, :3])
    rot = u @ vt
    if np.linalg.det(rot) < 0.0:
        u[:, -1] = -u[:, -1]
        rot = u @ vt
    out = np.eye(4)
    out[:3, :3] = rot
    out[:3, 3] = p[:3, 3]
    return out


# Stacks of twists and poses, for episodes stepped in lockstep (``NeedleEnv.run_episodes``).
# Each function gives, for every item, the very bits its one-pose counterpart gives: the same
# operations in the same order, and where a reduction or a product is involved the same
# routine on the same data layout. numpy's matmul runs a stack item by item with the routine
# a single item gets (matrix @ matrix: BLAS gemm, matrix @ vector: gemv, row @ column: the
# dot of ``ndarray.dot``, which ``np.linalg.norm`` of a vector uses), the linalg functions
# call LAPACK on each item (svd: gesdd, det: getrf), element-wise arithmetic rounds each
# element alone, and the Rodrigues coefficients come from the scalar function itself.
# ``tests/test_needle_lockstep.py`` checks the bits on 10,000 twists and poses.


def norms(vectors: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(v)`` of each row of ``vectors`` (k, n): sqrt of its own dot."""
    rows = np.ascontiguousarray(vectors, dtype=float)
    return np.sqrt(np.matmul(rows[:, None, :], rows[:, :, None])[:, 0, 0])


def hat_batch(w: np.ndarray) -> np.ndarray:
    """:func:`hat` of each row of ``w`` (k, 3): (k, 3, 3)."""
    out = np.zeros((len(w), 3, 3))
    out[:, 0, 1] = -w[:, 2]
    out[:, 0, 2] = w[:, 1]
    out[:, 1, 0] = w[:, 2]
    out[:, 1, 2] = -w[:, 0]
    out[:, 2, 0] = -w[:, 1]
    out[:, 2, 1] = w[:, 0]
    return out


def exp_batch(xi: np.ndarray) -> np.ndarray:
    """:func:`exp` of each twist of ``xi`` (k, 6): (k, 4, 4), bit for bit."""
    xi = np.asarray(xi, dtype=float)
    if xi.ndim != 2 or xi.shape[1] != 6:
        raise ValueError(f"xi must be a stack of twists of shape (k, 6), got shape {xi.shape}")
    w = np.ascontiguousarray(xi[:, 3:])
    v = np.ascontiguousarray(xi[:, :3])
    coefficients = np.array([_rodrigues_coefficients(float(t)) for t in norms(w)])
    coefficients = coefficients.reshape(len(xi), 3)[:, :, None, None]
    a, b, c = coefficients[:, 0], coefficients[:, 1], coefficients[:, 2]
    wx = hat_batch(w)
    wx2 = np.matmul(wx, wx)
    eye = np.eye(3)
    out = np.zeros((len(xi), 4, 4))
    out[:, 3, 3] = 1.0
    out[:, :3, :3] = eye + a * wx + b * wx2
    jacobians = eye + b * wx + c * wx2
    out[:, :3, 3] = np.matmul(jacobians, v[:, :, None])[:, :, 0]
    return out


def project_batch(p: np.ndarray) -> np.ndarray:
    """:func:`project` of each pose of ``p`` (k, 4, 4): (k, 4, 4), bit for bit."""
    p = np.asarray(p, dtype=float)
    u, _, vt = np.linalg.svd(p[:, :3, :3])
    rot = np.matmul(u, vt)
    for i in np.flatnonzero(np.linalg.det(rot) < 0.0):
        u[i, :, -1] = -u[i, :, -1]
        rot[i] = u[i] @ vt[i]
    out = np.zeros_like(p)
    out[:, 3, 3] = 1.0
    out[:, :3, :3] = rot
    out[:, :3, 3] = p[:, :3, 3]
    return out
