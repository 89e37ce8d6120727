"""Finite-element mesh and matrices of the catenary.

Both wires are Euler–Bernoulli beams under axial tension (Hermite cubic elements:
bending stiffness EI plus the consistent geometric stiffness of the tension). The
messenger wire (MW) has a node at every ``mw_element_ratio``-th contact-wire (CW)
node (1 or 2; all supports and droppers are MW nodes): it carries no moving load, so
elements twice as long as the CW's resolve it as well and save a quarter of the
unknowns. The DOFs (deflection, rotation of each wire) are numbered by position
along the line — at every node the CW pair, then the MW pair if there is one — so
the assembled matrices are banded with half-bandwidth 7 in both layouts. The mass
matrix is lumped (HRZ: ρAh/2 on each deflection, ρAh³/78 on each rotation) as in the
seeds' codes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from cwa.errors import InputError
from cwa.sim.model import Catenary

HALF_BANDWIDTH = 7


@dataclass(frozen=True, eq=False)
class Mesh:
    """Nodes and DOF numbering of the catenary model.

    Attributes
    ----------
    node_x_m : CW node positions [m], increasing, first and last at the end supports.
    support_nodes : CW node index of every support (ends included).
    dropper_nodes : CW node index of every dropper, line order.
    mw_nodes : CW node indices that are also MW nodes.
    cw_dofs : (deflection, rotation) DOF of every CW node, shape (n_nodes, 2).
    mw_dofs : (deflection, rotation) DOF of every MW node, shape (n_mw, 2).
    mw_of_node : MW node index of every CW node, −1 where the MW has none.
    """

    node_x_m: np.ndarray
    support_nodes: np.ndarray
    dropper_nodes: np.ndarray
    mw_nodes: np.ndarray
    cw_dofs: np.ndarray
    mw_dofs: np.ndarray
    mw_of_node: np.ndarray

    @property
    def n_dofs(self) -> int:
        """Number of unknowns."""
        return 2 * (self.node_x_m.size + self.mw_nodes.size)

    @property
    def mw_x_m(self) -> np.ndarray:
        """MW node positions [m]."""
        return self.node_x_m[self.mw_nodes]


def build_mesh(
    catenary: Catenary,
    element_length_m: float,
    elements_per_interval: int = 0,
    mw_element_ratio: int = 1,
) -> Mesh:
    """Place nodes at supports and droppers and split every interval into equal elements.

    Parameters
    ----------
    catenary : the line.
    element_length_m : largest CW element length [m] (used when ``elements_per_interval``
        is 0).
    elements_per_interval : fixed number of CW elements between neighbouring
        supports/droppers.
    mw_element_ratio : CW elements per MW element (1 or 2); with 2 the element count of
        every interval is rounded up to an even number.

    Returns
    -------
    Mesh
    """
    if mw_element_ratio not in (1, 2):
        raise InputError(f"mw_element_ratio must be 1 or 2, got {mw_element_ratio!r}")
    span = catenary.span_m
    in_span = np.concatenate(([0.0], np.asarray(catenary.dropper_positions_m, float)))
    keys = np.concatenate([k * span + in_span for k in range(catenary.n_spans)])
    keys = np.append(keys, catenary.n_spans * span)
    gaps = np.diff(keys)
    if elements_per_interval > 0:
        counts = np.full(gaps.size, elements_per_interval)
    else:
        counts = np.ceil(gaps / element_length_m - 1e-9).astype(int)
    counts = mw_element_ratio * np.ceil(counts / mw_element_ratio).astype(int)
    pieces = [keys[i] + gaps[i] * np.arange(counts[i]) / counts[i] for i in range(gaps.size)]
    node_x = np.append(np.concatenate(pieces), keys[-1])
    key_nodes = np.concatenate(([0], np.cumsum(counts)))
    per_span = len(in_span)
    is_support = np.zeros(keys.size, bool)
    is_support[::per_span] = True

    n_nodes = node_x.size
    mw_nodes = np.arange(0, n_nodes, mw_element_ratio)
    has_mw = np.zeros(n_nodes, bool)
    has_mw[mw_nodes] = True
    dofs_here = 2 + 2 * has_mw
    first = np.concatenate(([0], np.cumsum(dofs_here)[:-1]))
    cw_dofs = np.stack([first, first + 1], axis=1).astype(np.int64)
    mw_dofs = np.stack([first[mw_nodes] + 2, first[mw_nodes] + 3], axis=1).astype(np.int64)
    mw_of_node = np.full(n_nodes, -1, dtype=np.int64)
    mw_of_node[mw_nodes] = np.arange(mw_nodes.size)
    return Mesh(
        node_x_m=node_x,
        support_nodes=key_nodes[is_support],
        dropper_nodes=key_nodes[~is_support],
        mw_nodes=mw_nodes,
        cw_dofs=cw_dofs,
        mw_dofs=mw_dofs,
        mw_of_node=mw_of_node,
    )


def point_mass_nodes(catenary: Catenary, mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """Contact-wire node of every point mass (the nearest) and the masses [kg]."""
    if not catenary.cw_point_masses:
        return np.zeros(0, dtype=np.int64), np.zeros(0)
    x, m = np.asarray(catenary.cw_point_masses, dtype=float).T
    nodes = np.abs(mesh.node_x_m[None, :] - x[:, None]).argmin(axis=1)
    return nodes.astype(np.int64), m


def beam_element_matrices(length_m: np.ndarray, tension_n: float, ei_nm2: float) -> np.ndarray:
    """Stiffness matrices of tensioned Hermite beam elements, DOFs (w₁, θ₁, w₂, θ₂).

    Parameters
    ----------
    length_m : element lengths [m], shape (n,).
    tension_n : axial tension [N].
    ei_nm2 : bending stiffness [N·m²].

    Returns
    -------
    numpy.ndarray, shape (n, 4, 4), [N/m, N, N·m].
    """
    h = np.asarray(length_m, float)[:, None, None]
    bend = np.array([[12, 6, -12, 6], [6, 4, -6, 2], [-12, -6, 12, -6], [6, 2, -6, 4]], float)
    geo = np.array([[36, 3, -36, 3], [3, 4, -3, -1], [-36, -3, 36, -3], [3, -1, -3, 4]], float)
    # powers of h per entry: rotations carry one h each
    p = np.array([0, 1, 0, 1])
    hp = h ** (p[:, None] + p[None, :])
    return ei_nm2 / h**3 * bend * hp + tension_n / (30.0 * h) * geo * hp


def wire_stiffness(node_x_m: np.ndarray, tension_n: float, ei_nm2: float) -> sp.csr_matrix:
    """Sparse stiffness of one wire alone, DOFs (w, θ) per node [N/m, N, N·m]."""
    h = np.diff(node_x_m)
    ke = beam_element_matrices(h, tension_n, ei_nm2)
    dofs = 2 * np.arange(h.size)[:, None] + np.arange(4)[None, :]
    rows = np.repeat(dofs, 4, axis=1).ravel()
    cols = np.tile(dofs, (1, 4)).ravel()
    n = 2 * node_x_m.size
    return sp.csr_matrix((ke.ravel(), (rows, cols)), shape=(n, n))


def wire_weight_load(node_x_m: np.ndarray, weight_n_per_m: float) -> np.ndarray:
    """Consistent nodal load of a uniform downward weight, DOFs (w, θ) per node [N, N·m]."""
    h = np.diff(node_x_m)
    f = np.zeros(2 * node_x_m.size)
    q = -weight_n_per_m
    np.add.at(f, 2 * np.arange(h.size), q * h / 2)
    np.add.at(f, 2 * np.arange(h.size) + 1, q * h**2 / 12)
    np.add.at(f, 2 * np.arange(h.size) + 2, q * h / 2)
    np.add.at(f, 2 * np.arange(h.size) + 3, -q * h**2 / 12)
    return f


def wire_lumped_mass(node_x_m: np.ndarray, mass_kg_per_m: float) -> np.ndarray:
    """HRZ lumped mass of one wire, DOFs (w, θ) per node [kg, kg·m²]."""
    h = np.diff(node_x_m)
    rho = mass_kg_per_m
    m = np.zeros(2 * node_x_m.size)
    for end in (0, 2):
        np.add.at(m, 2 * np.arange(h.size) + end, rho * h / 2)
        np.add.at(m, 2 * np.arange(h.size) + end + 1, rho * h**3 / 78)
    return m


@dataclass(frozen=True, eq=False)
class Matrices:
    """Banded matrices of the linear catenary about its static state.

    Attributes
    ----------
    stiffness_band : K in upper band storage, ``[i, j]`` = K[i, i + j], shape (n, 8).
    mass : lumped mass diagonal [kg, kg·m²].
    fixed_dofs : DOFs held at zero (wire ends); decoupled with a unit diagonal in K.
    dropper_stiffness_n_per_m : stiffness of each dropper [N/m].
    """

    stiffness_band: np.ndarray
    mass: np.ndarray
    fixed_dofs: np.ndarray
    dropper_stiffness_n_per_m: np.ndarray


def dropper_stiffness(catenary: Catenary, dropper_length_m: np.ndarray) -> np.ndarray:
    """Axial stiffness of each dropper [N/m]: the preset value, or EA / length."""
    if catenary.dropper_stiffness_n_per_m > 0:
        return np.full(dropper_length_m.size, float(catenary.dropper_stiffness_n_per_m))
    return catenary.dropper_axial_rigidity_n / dropper_length_m


def assemble(catenary: Catenary, mesh: Mesh, dropper_length_m: np.ndarray) -> Matrices:
    """Assemble the banded stiffness and lumped mass of the whole catenary.

    Parameters
    ----------
    catenary : the line.
    mesh : its mesh.
    dropper_length_m : dropper lengths from shape finding [m] (masses, and stiffness
        when given as EA).

    Returns
    -------
    Matrices
    """
    n = mesh.n_dofs
    kb = np.zeros((n, HALF_BANDWIDTH + 1))
    mass = np.zeros(n)

    def add(rows: np.ndarray, cols: np.ndarray, vals: np.ndarray) -> None:
        upper = cols >= rows
        if np.any(cols[upper] - rows[upper] > HALF_BANDWIDTH):
            raise AssertionError("DOF numbering exceeds the half-bandwidth")
        np.add.at(kb, (rows[upper], cols[upper] - rows[upper]), vals[upper])

    for x, dofs, tension, ei, rho in (
        (
            mesh.node_x_m,
            mesh.cw_dofs,
            catenary.cw_tension_n,
            catenary.cw_bending_stiffness_nm2,
            catenary.cw_mass_kg_per_m,
        ),
        (
            mesh.mw_x_m,
            mesh.mw_dofs,
            catenary.mw_tension_n,
            catenary.mw_bending_stiffness_nm2,
            catenary.mw_mass_kg_per_m,
        ),
    ):
        ke = beam_element_matrices(np.diff(x), tension, ei)
        elem_dofs = np.concatenate([dofs[:-1], dofs[1:]], axis=1)
        rows = np.repeat(elem_dofs, 4, axis=1).ravel()
        cols = np.tile(elem_dofs, (1, 4)).ravel()
        add(rows, cols, ke.ravel())
        wire_mass = wire_lumped_mass(x, rho)
        mass[dofs[:, 0]] += wire_mass[0::2]
        mass[dofs[:, 1]] += wire_mass[1::2]

    kd = dropper_stiffness(catenary, dropper_length_m)
    cw = mesh.cw_dofs[mesh.dropper_nodes, 0]
    mw = mesh.mw_dofs[mesh.mw_of_node[mesh.dropper_nodes], 0]
    np.add.at(kb, (cw, 0), kd)
    np.add.at(kb, (mw, 0), kd)
    add(cw, mw, -kd)
    half_dropper = catenary.dropper_mass_kg_per_m * dropper_length_m / 2
    np.add.at(mass, cw, catenary.cw_clamp_mass_kg + half_dropper)
    np.add.at(mass, mw, catenary.mw_clamp_mass_kg + half_dropper)
    nodes, point_kg = point_mass_nodes(catenary, mesh)
    np.add.at(mass, mesh.cw_dofs[nodes, 0], point_kg)

    inner = mesh.support_nodes[1:-1]
    cw_inner = mesh.cw_dofs[inner, 0]
    mw_inner = mesh.mw_dofs[mesh.mw_of_node[inner], 0]
    np.add.at(kb, (cw_inner, 0), catenary.steady_arm_stiffness_n_per_m)
    np.add.at(mass, cw_inner, catenary.steady_arm_mass_kg)
    np.add.at(kb, (mw_inner, 0), catenary.mw_support_stiffness_n_per_m)

    ends = mesh.support_nodes[[0, -1]]
    fixed = np.sort(np.concatenate([mesh.cw_dofs[ends, 0], mesh.mw_dofs[mesh.mw_of_node[ends], 0]]))
    for dof in fixed:
        kb[dof, :] = 0.0
        for j in range(1, HALF_BANDWIDTH + 1):
            if dof - j >= 0:
                kb[dof - j, j] = 0.0
        kb[dof, 0] = 1.0
        mass[dof] = 0.0
    return Matrices(stiffness_band=kb, mass=mass, fixed_dofs=fixed, dropper_stiffness_n_per_m=kd)


def band_to_sparse(band: np.ndarray) -> sp.csr_matrix:
    """Full symmetric sparse matrix from upper band storage ``[i, j]`` = A[i, i + j]."""
    n, w = band.shape
    diags = [band[: n - j, j] for j in range(w)]
    upper = sp.diags(diags, list(range(w)), shape=(n, n), format="csr")
    return (upper + sp.triu(upper, 1).T).tocsr()


def wave_speed_check(catenary: Catenary, speed_m_per_s: float) -> None:
    """Raise InputError if the train is not slower than the CW wave speed."""
    c = catenary.cw_wave_speed_m_per_s
    if speed_m_per_s >= c:
        raise InputError(
            f"speed {speed_m_per_s * 3.6:.1f} km/h is not below the contact-wire wave speed "
            f"√(T/ρA) = {c * 3.6:.1f} km/h"
        )
