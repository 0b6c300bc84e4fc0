"""A straightforward numpy implementation of the fluid field (Eq 1-7, as documented in
docs/model.md), written independently of the C++ core to cross-check it, and used by the
benchmark as the numpy peer."""

from __future__ import annotations

import math

import numpy as np


def threat_function(p, center, axes, exps):  # Eq 1
    r = np.abs(p - center) / axes
    return float(np.sum(r ** (2.0 * exps)))


def threat_normal(p, center, axes, exps):  # Eq 2: n = grad F
    d = p - center
    return 2.0 * exps * (np.abs(d) / axes) ** (2.0 * exps - 1.0) * np.sign(d) / axes


def tangential_direction(n, theta):  # Eq 5
    t1 = np.array([n[1], -n[0], 0.0])
    t2 = np.array([n[0] * n[2], n[1] * n[2], -(n[0] ** 2 + n[1] ** 2)])
    nn = np.linalg.norm(n)
    if np.linalg.norm(t1) < 1e-12 * nn or np.linalg.norm(t2) < 1e-12 * nn * nn:
        t1 = np.array([1.0, 0.0, 0.0])
        t2 = np.cross(n / nn, t1)
    else:
        t1 = t1 / np.linalg.norm(t1)
        t2 = t2 / np.linalg.norm(t2)
    return math.cos(theta) * t1 + math.sin(theta) * t2


def weights(F):  # Eq 6, normalised
    F = np.asarray(F, dtype=float)
    K = len(F)
    if K == 1:
        return np.ones(1)
    f = np.maximum(F - 1.0, 0.0)
    w = np.ones(K)
    for k in range(K):
        for i in range(K):
            if i != k:
                w[k] *= f[i] / (f[i] + f[k]) if f[i] + f[k] > 0 else 0.5
    return w / w.sum() if w.sum() > 0 else np.full(K, 1.0 / K)


def ground_velocity(h, normal, beta, speed, safe_height=500.0, gain=1.0, min_height=1.0):  # Eq 3
    h = max(h, min_height)
    return gain * speed * (math.log1p(beta * safe_height / h) - math.log(2.0)) * np.asarray(normal)


def field_velocity(p, goal, threats, t, height, normal, beta, rho, sigma, theta, speed,
                   influence_radius=20000.0, moving_lambda=2.0, safe_height=500.0, gain=1.0):
    """Eq 7. threats: list of (center_at(t), velocity_at(t), axes, exps) callables/arrays;
    height/normal: terrain height and upward normal under p."""
    p = np.asarray(p, float)
    d = np.asarray(goal, float) - p
    flow = d * (speed / np.linalg.norm(d))
    flow = flow + ground_velocity(p[2] - height, normal, beta, speed, safe_height, gain)
    near = [(c, v, a, e) for (c, v, a, e) in threats if np.sum((c - p) ** 2) <= influence_radius**2]
    if not near:
        return flow
    F = [threat_function(p, c, a, e) for (c, v, a, e) in near]
    w = weights(F)
    M = np.zeros((3, 3))
    v_bar = np.zeros(3)
    for k, (c, v, a, e) in enumerate(near):
        n = threat_normal(p, c, a, e)
        tdir = tangential_direction(n, theta)
        R = -np.outer(n, n) / (abs(F[k]) ** (1.0 / rho) * (n @ n))
        T = np.outer(tdir, n) / (abs(F[k]) ** (1.0 / sigma) * np.linalg.norm(tdir) * np.linalg.norm(n))
        M += w[k] * (np.eye(3) + R + T)
        v_bar += w[k] * math.exp(-(max(F[k], 1.0) - 1.0) / moving_lambda) * np.asarray(v)
    return M @ (flow - v_bar) + v_bar


def kinematic_step(position, track, climb, unrestricted, dt, speed, turn_rate, climb_lo, climb_hi,
                   rate_up, rate_down):
    """Eq 8-9 without the ground-safety rule (for the benchmark's numpy peer)."""
    d = np.asarray(unrestricted) - position
    horiz = math.hypot(d[0], d[1])
    want_track = math.atan2(d[1], d[0]) if horiz > 1e-9 else track
    want_climb = math.atan2(d[2], horiz)
    turn = (want_track - track + math.pi) % (2 * math.pi) - math.pi
    turn = min(max(turn, -turn_rate * dt), turn_rate * dt)
    new_climb = min(max(want_climb, max(climb_lo, climb + rate_down * dt)), min(climb_hi, climb + rate_up * dt))
    mean = 0.5 * (climb + new_climb)
    dist = speed * dt * math.cos(mean)
    if abs(turn) < 1e-9:
        bx, by = dist, 0.0
    else:
        r = dist / turn
        bx, by = r * math.sin(turn), r * (1 - math.cos(turn))
    c, s = math.cos(track), math.sin(track)
    dx, dy = c * bx - s * by, s * bx + c * by
    return np.array([position[0] + dx, position[1] + dy, position[2] + math.hypot(dx, dy) * math.tan(mean)]), \
        track + turn, new_climb
