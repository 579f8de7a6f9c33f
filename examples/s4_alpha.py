#!/usr/bin/env python3
"""S4, offline: the normalized impulsive force L(α) = 1 / (nᵀ J D⁻¹ Jᵀ n) (thesis 4.6.2) over the
self-motion of the rigid thesis arm with its tip at (2, 0) on the floor y = 0 (n = (0, 1)):
the thesis' figure 4.3.

    python examples/s4_alpha.py [--out results/s4_alpha] [--points 3001]

Writes results/s4_alpha/{s4_alpha.png, s4_alpha.csv, summary.json} and prints the minimum and
L(10°), L(15°).

An implementation of its own (NumPy only, shares nothing with the Rust law): the arm is the thesis'
made rigid, links of 1 m with 10 kg point masses at their distal ends, no rotor inertia, so
D = Σ m_i J_iᵀ J_i with J_i the Jacobian of mass i. Each configuration that reaches (2, 0) is
fixed by the absolute angle θ₃ of link 3: the wrist is at (2, 0) − (cos θ₃, sin θ₃), links 1–2
reach it on two elbow branches, and |wrist| ≤ 2 limits |θ₃| to acos(1/4) = 75.5°. The contact
angle is α = asin(−u₃·n), u₃ the unit vector along link 3 towards the tip: α > 0 with joint 3
above the floor, α = 0 with link 3 parallel to it (α < 0 puts joint 3 inside the workpiece; it
is drawn dashed, for completeness).

How this compares with the thesis. L is smallest, 10 kg (the tip mass alone), at α = 0 on both
branches: with link 3 parallel to the floor a normal impulse on the tip mass is perpendicular to
the massless link 3, which pivots freely about joint 3, so no other mass takes part. It grows
quadratically away from 0 and reaches L(10°) ≈ 10.2 kg and L(15°) ≈ 10.4 kg. The thesis reads
its figure as "minimum impulsive force for α ∈ [10°, 15°]" and its figure 4.8 shows the arm
touching at 10°–15°: that interval is *near* the minimum (within 2–4 % of it), not at it; the
reading here agrees with the thesis' own remark (§4.6.1) that the smallest impulsive force comes
with the last link parallel to the surface. For comparison the script also prints a wall x = 2
(n = (−1, 0)) through the same point: there link 3 cannot lie parallel to the surface (the reach
of links 1–2 keeps α ≥ asin(1/4) = 14.5°) and L is smallest, ≈ 10.33 kg, next to that limit;
but the thesis circle (4.7.2) runs into the floor at (2, 0), not into a wall.
"""
from __future__ import annotations

import argparse
import json
import math
import os

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LENGTHS = np.array([1.0, 1.0, 1.0])
MASSES = np.array([10.0, 10.0, 10.0])
CONTACT = np.array([2.0, 0.0])
FLOOR_NORMAL = np.array([0.0, 1.0])


def point_jacobian(q: np.ndarray, link: int) -> np.ndarray:
    """2×3 Jacobian of the distal end of link `link` (0-based): column k is the derivative of
    Σ_{j ≤ link} l_j (cos θ_j, sin θ_j) with respect to q_k, θ_j = q_1 + … + q_j."""
    theta = np.cumsum(q)
    jac = np.zeros((2, 3))
    for k in range(3):
        for j in range(k, link + 1):
            jac[:, k] += LENGTHS[j] * np.array([-math.sin(theta[j]), math.cos(theta[j])])
    return jac


def mass_matrix(q: np.ndarray) -> np.ndarray:
    return sum(MASSES[i] * point_jacobian(q, i).T @ point_jacobian(q, i) for i in range(3))


def impulse_mass(q: np.ndarray, normal: np.ndarray) -> float:
    """L(q) = 1 / (nᵀ J D⁻¹ Jᵀ n), J the tip Jacobian (4.6.2)."""
    v = point_jacobian(q, 2).T @ normal
    return 1.0 / float(v @ np.linalg.solve(mass_matrix(q), v))


def tip(q: np.ndarray) -> np.ndarray:
    theta = np.cumsum(q)
    return np.array([np.sum(LENGTHS * np.cos(theta)), np.sum(LENGTHS * np.sin(theta))])


def configuration(alpha: float, elbow: int, normal: np.ndarray = FLOOR_NORMAL) -> np.ndarray | None:
    """Joint angles with the tip at CONTACT and contact angle `alpha` (rad) with the surface of
    `normal`; elbow = ±1 is the sign of q₂ (−1: elbow up, as in the start pose [90, −90, 0]°).
    None where links 1–2 cannot reach the wrist."""
    # Link 3 makes angle α with the surface line and points into it: u = cos α t − sin α n,
    # t the surface tangent (n turned by −90°).
    tangent = np.array([normal[1], -normal[0]])
    u = math.cos(alpha) * tangent - math.sin(alpha) * normal
    wrist = CONTACT - LENGTHS[2] * u
    r2 = float(wrist @ wrist)
    cos_q2 = (r2 - LENGTHS[0] ** 2 - LENGTHS[1] ** 2) / (2 * LENGTHS[0] * LENGTHS[1])
    if abs(cos_q2) > 1.0:
        return None
    q2 = elbow * math.acos(cos_q2)
    q1 = math.atan2(wrist[1], wrist[0]) - math.atan2(LENGTHS[1] * math.sin(q2), LENGTHS[0] + LENGTHS[1] * math.cos(q2))
    q3 = math.atan2(u[1], u[0]) - q1 - q2
    return np.array([q1, q2, q3])


def profile(alphas: np.ndarray, elbow: int, normal: np.ndarray = FLOOR_NORMAL) -> np.ndarray:
    """L over the contact angles `alphas` (rad) on one elbow branch (NaN where unreachable)."""
    out = np.full(alphas.shape, np.nan)
    for k, a in enumerate(alphas):
        q = configuration(a, elbow, normal)
        if q is not None:
            assert np.allclose(tip(q), CONTACT, atol=1e-12)
            out[k] = impulse_mass(q, normal)
    return out


def at(alpha_deg: float, elbow: int = -1, normal: np.ndarray = FLOOR_NORMAL) -> float:
    q = configuration(math.radians(alpha_deg), elbow, normal)
    return impulse_mass(q, normal)


def minimum(alphas: np.ndarray, values: np.ndarray) -> tuple[float, float]:
    """(α in deg, L) at the smallest finite value, refined by a parabola through its neighbours."""
    k = int(np.nanargmin(values))
    a, l = alphas[k], values[k]
    if 0 < k < len(values) - 1 and np.all(np.isfinite(values[k - 1:k + 2])):
        y0, y1, y2 = values[k - 1:k + 2]
        h = alphas[k + 1] - alphas[k]
        curvature = y0 - 2 * y1 + y2
        if curvature > 0:
            shift = 0.5 * (y0 - y2) / curvature
            a = alphas[k] + shift * h
            l = y1 - 0.25 * (y0 - y2) * shift
    return math.degrees(a), float(l)


def analyse(points: int = 3001) -> dict:
    limit = math.acos(0.25)
    alphas = np.linspace(-limit, limit, points)
    result = {'alpha_deg': np.degrees(alphas)}
    summary = {}
    for name, elbow in (('elbow_up', -1), ('elbow_down', 1)):
        values = profile(alphas, elbow)
        result[name] = values
        a_min, l_min = minimum(alphas, values)
        summary[name] = {'alpha_min_deg': a_min, 'L_min_kg': l_min, 'L_10deg_kg': at(10.0, elbow), 'L_15deg_kg': at(15.0, elbow)}
    wall = np.array([-1.0, 0.0])
    wall_alphas = np.linspace(-math.pi / 2, math.pi / 2, points)
    wall_values = np.fmin(profile(wall_alphas, 1, wall), profile(wall_alphas, -1, wall))
    a_wall, l_wall = minimum(wall_alphas, wall_values)
    reach_limit = math.degrees(math.asin(0.25))
    summary['wall_x2'] = {'alpha_min_deg': a_wall, 'L_min_kg': l_wall, 'reach_limit_deg': reach_limit,
                          'L_at_reach_limit_kg': at(reach_limit, 1, wall), 'note': 'n = (-1, 0), alpha measured from the wall'}
    return {'curves': result, 'summary': summary}


def plot(curves: dict, path: str, dpi: float = 120) -> None:
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    a = curves['alpha_deg']
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for name, style in (('elbow_up', 'C0'), ('elbow_down', 'C1')):
        values = curves[name]
        physical = a >= 0
        ax.plot(a[physical], values[physical], color=style, label=name.replace('_', ' '))
        ax.plot(a[~physical], values[~physical], color=style, ls='--', lw=0.8)
    ax.axvspan(10, 15, color='0.85', label='thesis: 10°–15°')
    ax.axhline(10.0, color='k', lw=0.6, ls=':')
    ax.set_xlabel('contact angle α between link 3 and the floor (deg)')
    ax.set_ylabel('L = 1 / (nᵀ J D⁻¹ Jᵀ n)  (kg)')
    ax.set_title('Normalized impulsive force at (2, 0), floor n = (0, 1) (thesis fig. 4.3)')
    ax.set_ylim(0, min(200.0, float(np.nanmax([curves['elbow_up'], curves['elbow_down']])) * 1.05))
    ax.legend()
    inset = ax.inset_axes([0.6, 0.1, 0.34, 0.38])
    near = np.abs(a) <= 20
    for name, style in (('elbow_up', 'C0'), ('elbow_down', 'C1')):
        inset.plot(a[near], curves[name][near], color=style)
    inset.axvspan(10, 15, color='0.85')
    inset.set_title('|α| ≤ 20°', fontsize=8)
    inset.tick_params(labelsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--out', default=os.path.join(ROOT, 'results', 's4_alpha'))
    parser.add_argument('--points', type=int, default=3001)
    parser.add_argument('--dpi', type=float, default=120, help='resolution of the PNG figure')
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    analysis = analyse(args.points)
    curves, summary = analysis['curves'], analysis['summary']
    plot(curves, os.path.join(args.out, 's4_alpha.png'), dpi=args.dpi)
    header = 'alpha_deg,L_elbow_up_kg,L_elbow_down_kg'
    table = np.column_stack([curves['alpha_deg'], curves['elbow_up'], curves['elbow_down']])
    np.savetxt(os.path.join(args.out, 's4_alpha.csv'), table, delimiter=',', header=header, comments='')
    with open(os.path.join(args.out, 'summary.json'), 'w') as f:
        json.dump(summary, f, indent=2)
    for name in ('elbow_up', 'elbow_down'):
        s = summary[name]
        print(f"{name:10s}: minimum L = {s['L_min_kg']:.4f} kg at alpha = {s['alpha_min_deg']:+.3f} deg; "
              f"L(10 deg) = {s['L_10deg_kg']:.4f} kg, L(15 deg) = {s['L_15deg_kg']:.4f} kg")
    w = summary['wall_x2']
    print(f"wall x = 2 : minimum L = {w['L_min_kg']:.4f} kg at alpha = {w['alpha_min_deg']:+.3f} deg from the wall "
          f"(reach limit {w['reach_limit_deg']:.2f} deg: L = {w['L_at_reach_limit_kg']:.4f} kg)")
    print(f"wrote {args.out}")


if __name__ == '__main__':
    main()
