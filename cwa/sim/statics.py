"""Shape finding: dropper lengths that give the contact wire its design height profile.

The contact wire (CW) is held at its design heights — zero at the supports, a
parabolic pre-sag in every span — at the dropper and steady-arm points and loaded by
its own weight and the CW dropper clamps; the holding forces are the static dropper
tensions and steady-arm forces. The messenger wire (MW) carries those tensions plus
the dropper wires' and MW clamps' weight and its own, held at the encumbrance height
at its supports. Dropper length = MW height − CW height at each dropper. The linear
dynamic model (:mod:`cwa.sim.assembly`) is written about this state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla

from cwa.errors import InputError
from cwa.sim.assembly import Mesh, point_mass_nodes, wire_stiffness, wire_weight_load
from cwa.sim.model import GRAVITY_M_PER_S2, Catenary


@dataclass(frozen=True, eq=False)
class StaticState:
    """Static equilibrium of the catenary under gravity.

    Attributes
    ----------
    cw_height_m, cw_slope : CW height [m] (0 at the supports) and slope [–] at the nodes.
    mw_height_m, mw_slope : MW height [m] and slope [–] at the MW nodes (``mesh.mw_nodes``).
    dropper_tension_n : force each dropper exerts on the CW [N] (line order).
    dropper_length_m : dropper lengths [m].
    cw_support_force_n : upward force on the CW at every support [N] (steady arms; the
        end values are the anchorage reactions).
    mw_support_force_n : upward force on the MW at every support [N].
    """

    cw_height_m: np.ndarray
    cw_slope: np.ndarray
    mw_height_m: np.ndarray
    mw_slope: np.ndarray
    dropper_tension_n: np.ndarray
    dropper_length_m: np.ndarray
    cw_support_force_n: np.ndarray
    mw_support_force_n: np.ndarray


def design_profile_m(catenary: Catenary, position_m: np.ndarray) -> np.ndarray:
    """Design CW height: zero at supports, parabolic pre-sag per span [m]."""
    xi = np.mod(np.asarray(position_m, float), catenary.span_m) / catenary.span_m
    return -4.0 * catenary.max_presag_m * xi * (1.0 - xi)


def _held_solve(k, load, held, held_values):
    """Solve K u = load with u[held] prescribed; return u and the holding forces."""
    n = k.shape[0]
    free = np.setdiff1d(np.arange(n), held)
    u = np.zeros(n)
    u[held] = held_values
    rhs = load[free] - k[free][:, held] @ held_values
    u[free] = spla.spsolve(k[free][:, free].tocsc(), rhs)
    reaction = k[held] @ u - load[held]
    return u, reaction


def find_shape(catenary: Catenary, mesh: Mesh, n_iterations: int = 4) -> StaticState:
    """Static shape of the catenary and the dropper lengths (shape finding).

    Parameters
    ----------
    catenary : the line.
    mesh : its mesh.
    n_iterations : passes of the fixed point on the dropper wires' own weight, which
        depends on their length.

    Returns
    -------
    StaticState

    Raises
    ------
    InputError
        If a dropper would need a non-positive length or compression.
    """
    g = GRAVITY_M_PER_S2
    x = mesh.node_x_m
    drop = mesh.dropper_nodes
    sup = mesh.support_nodes

    k_cw = wire_stiffness(x, catenary.cw_tension_n, catenary.cw_bending_stiffness_nm2)
    load_cw = wire_weight_load(x, catenary.cw_mass_kg_per_m * g)
    load_cw[2 * drop] -= catenary.cw_clamp_mass_kg * g
    point_nodes, point_kg = point_mass_nodes(catenary, mesh)
    np.add.at(load_cw, 2 * point_nodes, -point_kg * g)
    held_nodes = np.sort(np.concatenate([sup, drop]))
    u_cw, r_cw = _held_solve(
        k_cw, load_cw, 2 * held_nodes, design_profile_m(catenary, x[held_nodes])
    )
    reaction = dict(zip(held_nodes.tolist(), r_cw, strict=True))
    tension = np.array([reaction[i] for i in drop.tolist()])
    cw_support = np.array([reaction[i] for i in sup.tolist()])
    if np.any(tension <= 0):
        raise InputError("shape finding: a dropper would be in compression; check the geometry")

    x_mw = mesh.mw_x_m
    drop_mw = mesh.mw_of_node[drop]
    sup_mw = mesh.mw_of_node[sup]
    k_mw = wire_stiffness(x_mw, catenary.mw_tension_n, catenary.mw_bending_stiffness_nm2)
    base_mw = wire_weight_load(x_mw, catenary.mw_mass_kg_per_m * g)
    length = np.full(drop.size, catenary.encumbrance_m)
    for _ in range(n_iterations):
        load_mw = base_mw.copy()
        hanging = (
            tension + (catenary.mw_clamp_mass_kg + catenary.dropper_mass_kg_per_m * length) * g
        )
        load_mw[2 * drop_mw] -= hanging
        u_mw, r_mw = _held_solve(
            k_mw, load_mw, 2 * sup_mw, np.full(sup.size, catenary.encumbrance_m)
        )
        length = u_mw[2 * drop_mw] - u_cw[2 * drop]
        if np.any(length <= 0):
            raise InputError(
                "shape finding: the messenger wire sags below the contact wire "
                f"(shortest dropper {length.min():.3f} m); raise encumbrance_m or mw_tension_n"
            )
    return StaticState(
        cw_height_m=u_cw[0::2],
        cw_slope=u_cw[1::2],
        mw_height_m=u_mw[0::2],
        mw_slope=u_mw[1::2],
        dropper_tension_n=tension,
        dropper_length_m=length,
        cw_support_force_n=cw_support,
        mw_support_force_n=r_mw,
    )
