"""Run a pantograph–catenary simulation: prepare the model once, integrate, collect.

Time integration: Newmark average acceleration (γ = ½, β = ¼), unconditionally stable
with no numerical damping; damping comes from Rayleigh C = α M + β K. The catenary is
linear about its static equilibrium (shape finding), so K_eff = K + 4/dt² M + 2/dt C
is factorised once per mesh and time step and reused across runs (wear offsets,
pantographs); contact and slack droppers enter as local corrections computed with
columns of K_eff⁻¹ (see :func:`cwa.kernels.catenary.run_newmark`).
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
from numba import config as numba_config
from scipy.linalg import cholesky_banded

from cwa.errors import InputError
from cwa.kernels import catenary as kernel
from cwa.sim.assembly import (
    Matrices,
    Mesh,
    assemble,
    build_mesh,
    wave_speed_check,
)
from cwa.sim.checks import check_contact_resolved, check_run_size
from cwa.sim.model import Catenary, ContactOffset, Pantograph, RunSettings, changed_line
from cwa.sim.results import SimulationResult
from cwa.sim.statics import StaticState, find_shape

#: Relative size below which a column entry of K_eff⁻¹ is dropped (Cholesky scaling).
LOCAL_SOLVE_TOLERANCE = 1e-14
#: Grid on which contact offsets are resampled for the kernel [m].
OFFSET_GRID_M = 0.01
_MAX_SLACK_DROPPERS = 60
_CACHE_SIZE = 4


@dataclass(frozen=True, eq=False)
class CatenaryModel:
    """A catenary meshed, shape-found and factorised for one time step.

    Attributes
    ----------
    catenary, mesh, static, matrices : the description and its discrete model.
    time_step_s : the time step K_eff was factorised for [s].
    lower_band, upper_band, inv_diag, sqrt_diag : L D Lᵀ factor of K_eff in the
        kernel's storage (see :mod:`cwa.kernels.catenary`).
    dropper_columns, dropper_column_start, dropper_column_width : the local column
        K_eff⁻¹ (e_CW − e_MW) of every dropper, used when it goes slack.
    """

    catenary: Catenary
    mesh: Mesh
    static: StaticState
    matrices: Matrices
    time_step_s: float
    lower_band: np.ndarray
    upper_band: np.ndarray
    inv_diag: np.ndarray
    sqrt_diag: np.ndarray
    dropper_columns: np.ndarray
    dropper_column_start: np.ndarray
    dropper_column_width: np.ndarray

    @property
    def dropper_dofs(self) -> tuple[np.ndarray, np.ndarray]:
        """CW and MW deflection DOF of every dropper."""
        mesh = self.mesh
        cw = mesh.cw_dofs[mesh.dropper_nodes, 0]
        return cw, mesh.mw_dofs[mesh.mw_of_node[mesh.dropper_nodes], 0]


def _effective_band(catenary: Catenary, matrices: Matrices, dt: float) -> np.ndarray:
    a0, a1 = 4.0 / dt**2, 2.0 / dt
    band = (1.0 + a1 * catenary.rayleigh_stiffness_s) * matrices.stiffness_band
    band[:, 0] += (a0 + a1 * catenary.rayleigh_mass_per_s) * matrices.mass
    return band


def _ldl_factors(band: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """L D Lᵀ of a banded SPD matrix via LAPACK's banded Cholesky."""
    n, w = band.shape
    chol = cholesky_banded(np.ascontiguousarray(band.T), lower=True)  # chol[j, i] = C[i+j, i]
    diag = chol[0]
    unit = chol[1:] / diag[None, :]  # unit[j-1, i] = L[i+j, i]
    bw = w - 1
    upper = np.zeros((n, bw))
    lower = np.zeros((n, bw))
    for j in range(bw):
        upper[: n - j - 1, j] = unit[j, : n - j - 1]
        lower[j + 1 :, j] = unit[j, : n - j - 1]
    return lower, upper, 1.0 / diag**2, diag


def _dropper_columns(mesh: Mesh, lower, upper, inv_d, sqrt_d):
    n = mesh.n_dofs
    cw = mesh.cw_dofs[mesh.dropper_nodes, 0]
    mw = mesh.mw_dofs[mesh.mw_of_node[mesh.dropper_nodes], 0]
    buf = np.zeros(n)
    pieces, start = [], np.zeros(cw.size, dtype=np.int64)
    for d in range(cw.size):
        idx = np.array([cw[d], mw[d]], dtype=np.int64)
        lo, hi = kernel.local_solve(
            lower,
            upper,
            inv_d,
            sqrt_d,
            idx,
            np.array([1.0, -1.0]),
            2,
            buf,
            LOCAL_SOLVE_TOLERANCE,
        )
        start[d] = lo
        pieces.append(buf[lo:hi].copy())
    width = np.array([p.size for p in pieces], dtype=np.int64)
    columns = np.zeros((cw.size, int(width.max()) if cw.size else 0))
    for d, p in enumerate(pieces):
        columns[d, : p.size] = p
    return columns, start, width


_cache: OrderedDict = OrderedDict()


def prepare_catenary(catenary: Catenary, settings: RunSettings) -> CatenaryModel:
    """Mesh, shape-find, assemble and factorise a catenary for ``settings``' time step.

    The last few models are cached by (catenary, mesh settings, time step), so runs
    that differ only in wear offsets or pantograph reuse the factorisation.

    Parameters
    ----------
    catenary : the line.
    settings : run settings (element size and time step are used).

    Returns
    -------
    CatenaryModel
    """
    dt = settings.time_step_s
    key = (
        catenary,
        settings.element_length_m,
        settings.elements_per_interval,
        settings.mw_element_ratio,
        round(dt, 15),
    )
    if key in _cache:
        _cache.move_to_end(key)
        return _cache[key]
    mesh = build_mesh(
        catenary,
        settings.element_length_m,
        settings.elements_per_interval,
        settings.mw_element_ratio,
    )
    static = find_shape(catenary, mesh)
    matrices = assemble(catenary, mesh, static.dropper_length_m)
    lower, upper, inv_d, sqrt_d = _ldl_factors(_effective_band(catenary, matrices, dt))
    columns, start, width = _dropper_columns(mesh, lower, upper, inv_d, sqrt_d)
    model = CatenaryModel(
        catenary, mesh, static, matrices, dt, lower, upper, inv_d, sqrt_d, columns, start, width
    )
    _cache[key] = model
    if len(_cache) > _CACHE_SIZE:
        _cache.popitem(last=False)
    return model


@dataclass(frozen=True, eq=False)
class PantographMatrices:
    """Lumped pantograph model: DOFs are the strips, then the lower masses.

    Attributes
    ----------
    mass : masses [kg]; stiffness [N/m], damping [N·s/m] : full matrices.
    strip_dofs : DOF of each strip; uplift_dof : DOF the uplift acts on.
    """

    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    strip_dofs: np.ndarray
    uplift_dof: int


def pantograph_matrices(pantograph: Pantograph) -> PantographMatrices:
    """Mass, stiffness and damping of a pantograph with its head split into strips."""
    ns = pantograph.n_strips
    n_lower = len(pantograph.masses_kg) - 1
    n = ns + n_lower
    mass = np.concatenate(
        (np.full(ns, pantograph.masses_kg[0] / ns), np.asarray(pantograph.masses_kg[1:], float))
    )
    k = np.zeros((n, n))
    c = np.zeros((n, n))

    def link(mat: np.ndarray, i: int, j: int | None, value: float) -> None:
        mat[i, i] += value
        if j is not None:
            mat[j, j] += value
            mat[i, j] -= value
            mat[j, i] -= value

    below_head = ns if n_lower else None
    for s in range(ns):
        link(k, s, below_head, pantograph.stiffness_n_per_m[0] / ns)
        link(c, s, below_head, pantograph.damping_ns_per_m[0] / ns)
    for m in range(1, n_lower + 1):
        i = ns + m - 1
        j = i + 1 if m < n_lower else None
        link(k, i, j, pantograph.stiffness_n_per_m[m])
        link(c, i, j, pantograph.damping_ns_per_m[m])
    return PantographMatrices(mass, k, c, np.arange(ns), n - 1)


def _offset_grid(length_m: float, offsets: list[ContactOffset]) -> np.ndarray:
    grid = np.arange(0.0, length_m + OFFSET_GRID_M, OFFSET_GRID_M)
    total = np.zeros(grid.size)
    for off in offsets:
        total += np.interp(grid, off.position_m, off.offset_mm, left=0.0, right=0.0) / 1000.0
    return total


_compiled = False


def ensure_compiled() -> float:
    """Compile (or load from cache) the kernels on a tiny case; return the seconds taken."""
    global _compiled
    if _compiled or numba_config.DISABLE_JIT:
        return 0.0
    start = time.perf_counter()
    tiny = Catenary(
        n_spans=3,
        span_m=10.0,
        dropper_positions_m=(5.0,),
        cw_tension_n=1e4,
        mw_tension_n=1e4,
        cw_mass_kg_per_m=1.0,
        mw_mass_kg_per_m=1.0,
        cw_bending_stiffness_nm2=100.0,
        mw_bending_stiffness_nm2=100.0,
        encumbrance_m=1.0,
        max_presag_m=0.0,
        dropper_stiffness_n_per_m=1e5,
        dropper_axial_rigidity_n=0.0,
        dropper_mass_kg_per_m=0.0,
        cw_clamp_mass_kg=0.0,
        mw_clamp_mass_kg=0.0,
        steady_arm_stiffness_n_per_m=0.0,
        steady_arm_mass_kg=0.0,
        mw_support_stiffness_n_per_m=1e5,
        rayleigh_mass_per_s=0.0,
        rayleigh_stiffness_s=0.0,
        analysed_spans=(1, 3),
    )
    pan = Pantograph((5.0, 10.0), (5000.0, 50.0), (10.0, 50.0), 100.0)
    settings = RunSettings(speed_kmh=50.0, output_spacing_m=0.5, element_length_m=1.0)
    _simulate(tiny, pan, settings, [], False, 0.0)
    _compiled = True
    return time.perf_counter() - start


def integrate_free(
    model: CatenaryModel,
    displacement: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    n_steps: int,
) -> None:
    """Advance the catenary alone (no pantograph) ``n_steps`` time steps, in place.

    Parameters
    ----------
    model : the prepared catenary (its time step is used).
    displacement, velocity, acceleration : state about the static equilibrium
        [m, m/s, m/s²], DOF order of :mod:`cwa.sim.assembly`; overwritten.
    n_steps : number of steps.
    """
    ensure_compiled()
    mesh = model.mesh
    cat = model.catenary
    drop_cw, drop_mw = model.dropper_dofs
    none_i = np.zeros(0, dtype=np.int64)
    none_f = np.zeros(0)
    kernel.run_newmark(
        model.matrices.stiffness_band,
        model.lower_band,
        model.upper_band,
        model.inv_diag,
        model.sqrt_diag,
        model.matrices.mass,
        cat.rayleigh_mass_per_s,
        cat.rayleigh_stiffness_s,
        model.time_step_s,
        displacement,
        velocity,
        acceleration,
        mesh.node_x_m,
        model.static.cw_height_m,
        model.static.cw_slope,
        mesh.cw_dofs,
        drop_cw,
        drop_mw,
        model.static.dropper_tension_n,
        model.matrices.dropper_stiffness_n_per_m,
        model.dropper_columns,
        model.dropper_column_start,
        model.dropper_column_width,
        none_i,
        np.zeros((0, 0)),
        none_f,
        np.zeros((0, 0)),
        none_f.copy(),
        none_f.copy(),
        none_f.copy(),
        none_i,
        none_f,
        none_f,
        1.0,
        0.0,
        0.0,
        n_steps,
        n_steps + 1,
        0.0,
        1.0,
        np.zeros(2),
        LOCAL_SOLVE_TOLERANCE,
        _MAX_SLACK_DROPPERS,
        np.zeros((0, 0)),
        none_f.copy(),
        np.zeros(4, dtype=np.int64),
    )


def simulate(
    catenary: Catenary,
    pantograph: Pantograph,
    settings: RunSettings,
    wear_offset: ContactOffset | None = None,
    height_irregularity: ContactOffset | None = None,
    progress: bool | None = None,
) -> SimulationResult:
    """Simulate one or two pantographs running along the catenary.

    The first pantograph's head centre starts at the first support (position 0; the
    last support with ``settings.reverse``) and the run ends when the last pantograph
    reaches the other end. Beyond the ends of the line the strips run on a rigid wire
    at support height, so every pantograph enters the line at its static equilibrium;
    the catenary starts at its static equilibrium. Models are cached per (catenary,
    mesh, time step), so repeated runs (wear offsets, pantographs) skip the assembly
    and factorisation.

    Parameters
    ----------
    catenary, pantograph, settings : the case.
    wear_offset : thickness loss z_w(x) [mm] (nominal − average thickness), seed eq. 14.
    height_irregularity : installation height irregularity [mm], entering the same way
        (positive = contact-wire underside higher).
    progress : show a progress bar; by default when stderr is a terminal and the run
        is expected to last more than a few seconds.

    Returns
    -------
    SimulationResult
    """
    wave_speed_check(catenary, settings.speed_m_per_s)
    check_run_size(catenary, settings)
    check_contact_resolved(pantograph, settings)
    offsets = [o for o in (wear_offset, height_irregularity) if o is not None]
    catenary = changed_line(
        catenary, settings.added_cw_masses, settings.added_steady_arm_mass_kg, settings.presag_m
    )
    if settings.reverse:
        if not catenary.is_mirror_symmetric:
            raise InputError(
                "reverse running needs droppers placed symmetrically in the span, got "
                f"{list(catenary.dropper_positions_m)} in {catenary.span_m} m"
            )
        length = catenary.length_m
        offsets = [ContactOffset(length - o.position_m[::-1], o.offset_mm[::-1]) for o in offsets]
        if catenary.cw_point_masses:
            catenary = dataclasses.replace(
                catenary,
                cw_point_masses=tuple((length - x, m) for x, m in catenary.cw_point_masses),
                sources=catenary.sources,
            )
    compile_s = ensure_compiled()
    return _simulate(catenary, pantograph, settings, offsets, progress, compile_s)


def _simulate(catenary, pantograph, settings, offsets, progress, compile_s) -> SimulationResult:
    start_wall = time.perf_counter()
    model = prepare_catenary(catenary, settings)
    dt = model.time_step_s
    v = settings.speed_m_per_s
    mesh = model.mesh
    n = mesh.n_dofs

    pm = pantograph_matrices(pantograph)
    n_pan = settings.n_pantographs
    npd = pm.mass.size
    p_mass = np.tile(pm.mass, n_pan)
    p_k = np.kron(np.eye(n_pan), pm.stiffness)
    p_c = np.kron(np.eye(n_pan), pm.damping)
    p_inv = np.linalg.inv(p_k + 4.0 / dt**2 * np.diag(p_mass) + 2.0 / dt * p_c)
    ns = pantograph.n_strips
    strip_offsets_one = (np.arange(ns) - (ns - 1) / 2.0) * pantograph.strip_spacing_m
    strip_offsets_one = strip_offsets_one[::-1]  # strip 1 is the leading one
    head_offsets = -settings.trailing_distance_m * np.arange(n_pan)
    strip_dof = np.concatenate([p * npd + pm.strip_dofs for p in range(n_pan)]).astype(np.int64)
    strip_offset = np.concatenate([h + strip_offsets_one for h in head_offsets])
    strip_pan = np.repeat(np.arange(n_pan), ns)
    preload = np.full(strip_dof.size, pantograph.uplift_force_n(settings.speed_kmh) / ns)

    # pantographs at rest on the rigid wire at support height (q = 0 by construction)
    q = np.zeros(n_pan * npd)
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    u = np.zeros(n)
    ud = np.zeros(n)
    udd = np.zeros(n)

    travel = catenary.length_m - head_offsets[-1]
    n_out = int(np.floor(travel / settings.output_spacing_m + 1e-9))
    if n_out < 2:
        raise InputError("the run is shorter than two output samples")
    every = settings.steps_per_output
    forces = np.zeros((n_out, strip_dof.size))
    sup_dof = mesh.cw_dofs[mesh.support_nodes, 0]
    uplift = np.zeros(sup_dof.size)
    drop_cw, drop_mw = model.dropper_dofs
    offset = _offset_grid(catenary.length_m, offsets)
    stats = np.zeros(4, dtype=np.int64)
    max_c = strip_dof.size + _MAX_SLACK_DROPPERS
    cw_height = np.ascontiguousarray(model.static.cw_height_m)
    cw_slope = np.ascontiguousarray(model.static.cw_slope)

    n_chunks = max(1, min(100, n_out // 200))
    bounds = np.linspace(0, n_out, n_chunks + 1).astype(int)
    expected_s = n_out * every * n * 2.5e-9
    show = progress if progress is not None else (sys.stderr.isatty() and expected_s > 3.0)
    bar = None
    if show:
        from tqdm import tqdm

        bar = tqdm(total=n_out, unit="sample", desc="simulate", file=sys.stderr, leave=False)
    max_iter = unsettled = overflow = slack = 0
    try:
        for k0, k1 in zip(bounds[:-1], bounds[1:], strict=True):
            x0 = v * k0 * every * dt
            kernel.run_newmark(
                model.matrices.stiffness_band,
                model.lower_band,
                model.upper_band,
                model.inv_diag,
                model.sqrt_diag,
                model.matrices.mass,
                catenary.rayleigh_mass_per_s,
                catenary.rayleigh_stiffness_s,
                dt,
                u,
                ud,
                udd,
                mesh.node_x_m,
                cw_height,
                cw_slope,
                mesh.cw_dofs,
                drop_cw,
                drop_mw,
                model.static.dropper_tension_n,
                model.matrices.dropper_stiffness_n_per_m,
                model.dropper_columns,
                model.dropper_column_start,
                model.dropper_column_width,
                sup_dof,
                p_inv,
                p_mass,
                p_c,
                q,
                qd,
                qdd,
                strip_dof,
                strip_offset,
                preload,
                settings.contact_stiffness_n_per_m,
                x0,
                v,
                (k1 - k0) * every,
                every,
                0.0,
                OFFSET_GRID_M,
                offset,
                LOCAL_SOLVE_TOLERANCE,
                max_c,
                forces[k0:k1],
                uplift,
                stats,
            )
            max_iter = max(max_iter, int(stats[0]))
            unsettled += int(stats[1])
            overflow += int(stats[2])
            slack += int(stats[3])
            if bar is not None:
                bar.update(k1 - k0)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - start_wall
    t = (np.arange(n_out) + 1) * every * dt
    simulated = float(t[-1])
    strip_x = v * t[:, None] + strip_offset[None, :]
    head_x = v * t[:, None] + head_offsets[None, :]
    if settings.reverse:
        # the run was made on the mirrored line: map positions back
        strip_x = catenary.length_m - strip_x
        head_x = catenary.length_m - head_x
        uplift = uplift[::-1]
    return SimulationResult(
        time_s=t,
        strip_position_m=strip_x,
        strip_force_n=forces,
        strip_pantograph=strip_pan,
        head_position_m=head_x,
        speed_m_per_s=v,
        support_position_m=mesh.node_x_m[mesh.support_nodes],
        support_max_uplift_m=uplift,
        analysed_section_m=catenary.analysed_section_m,
        timing={
            "wall_s": wall,
            "compile_s": compile_s,
            "simulated_s": simulated,
            "realtime_factor": simulated / wall,
        },
        solver={
            "max_active_set_iterations": max_iter,
            "unsettled_steps": unsettled,
            "constraint_overflows": overflow,
            "mean_slack_droppers": slack / max(n_out * every, 1),
        },
    )
