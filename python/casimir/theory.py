"""The theory beside the measurements (docs/model.md): the homogeneous
mean-field state with its Enskog transport coefficients, the structure
factors of fluctuating hydrodynamics, and the predicted fluctuation-induced
force between two intruders (Cattuto et al., PRL 96, 178001 (2006)).

The same computations as ``casimir theory``, ``casimir theory force`` and
``casimir theory structure``. Units: d = m = 1, energies in e0 and times in
t0 of a bath of intensity Γ (Γ = 1 e0/t0 makes e0 = t0 = 1); α = 1 is the
elastic equilibrium gas at T = 1 without bath. Bad arguments raise
``casimir.SceneError`` naming the argument.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _casimir

__all__ = [
    "ColdLayers",
    "ForcePrediction",
    "cold_layers",
    "drift",
    "force",
    "force_boundary",
    "force_drift_free",
    "force_layers",
    "force_momentum",
    "mean_field",
    "structure",
]


def _flat(values: ArrayLike) -> tuple[tuple[int, ...], NDArray[np.float64]]:
    """The shape of ``values`` and its entries as one contiguous float64 row,
    which the bindings take."""
    a = np.asarray(values, dtype=np.float64)
    return a.shape, np.ascontiguousarray(a.reshape(-1))


def _threads(threads: int | None) -> int | None:
    return None if threads is None else int(threads)


def mean_field(
    density: float,
    restitution: float,
    gamma: float = 1.0,
    boxes: Sequence[float] = (),
) -> dict[str, Any]:
    """The homogeneous (mean-field) state of the driven fluid, as
    ``casimir theory --json`` prints it.

    Args:
        density: number density n (d⁻²), in (0, 2/√3).
        restitution: normal restitution α, in (0, 1].
        gamma: bath intensity Γ (e0/t0), > 0.
        boxes: box sides L (d) whose predicted temperature correction ΔT/T0
            in an L × L box is added (``temperature_correction``).

    Returns:
        A dict with, among others:
        ``temperature_mean_field`` T0 (e0), ``collision_frequency_mean_field``
        ν0 = 2nχ√(πT0) (t0⁻¹), ``cooling_rate`` ζ0 (t0⁻¹),
        ``mean_free_path`` l0 (d), ``pressure`` p0 = T0 H(n) (e0/d²),
        ``area_fraction`` φ, ``contact_value`` χ, ``h`` H(n) (d⁻²), ``h1``
        H'(n), ``h2`` H''(n)/2 (d²); ``transport``: ``shear_viscosity`` η and
        ``bulk_viscosity`` γ ((m e0)^½/d), ``thermal_conductivity`` κ
        ((e0/m)^½/d), ``mu`` μ of q = −κ∇T − μ∇n (e0^(3/2) d/m^½),
        ``cooling_rate_divergence`` ζ_U; ``prefactors``: the small-k
        limits S⁰_AB = k² S_AB(k) (``nn`` d⁻⁴, ``n_temp`` e0/d², ``temp_temp``
        e0², ``long`` and ``trans`` e0); ``c_prefactor`` C = H1 S⁰_nT +
        T0 H2 S⁰_nn (e0/d²) and ``c_sign_change_density`` (d⁻², None if
        none), also with the Enskog kernel (``_enskog``);
        ``cutoff_wavenumber`` k_c (d⁻¹); ``temperature_log_slope`` B of
        T/T0 = A + B ln L and ``temperature_correction`` (one entry per box).
    """
    return json.loads(
        _casimir.mean_field_json(float(density), float(restitution), float(gamma), [float(b) for b in boxes])
    )


class ForcePrediction(NamedTuple):
    """The predicted reduced force F2·D/T0 between the intruders (positive:
    repulsion), each an array shaped like the separations given."""

    full: NDArray[np.float64]
    """From the full structure factors S(k)."""
    k2: NDArray[np.float64]
    """From their k⁻² part alone (the long-range, Casimir-like part)."""


def force(
    box: float,
    diameter: float,
    separations: ArrayLike,
    density: float = 0.366,
    restitution: float = 0.8,
    kernel: str = "elastic",
    gamma: float = 1.0,
    cutoff_scale: float = 1.0,
) -> ForcePrediction:
    """The predicted force F2·D/T0 between two intruders in an L × L box,
    as ``casimir theory force`` computes it.

    Args:
        box: box side L (d), > 2D.
        diameter: intruder diameter D (d).
        separations: centre-to-centre separations R (d), each in (D, L − D);
            a number or an array of any shape.
        density: grain number density n (d⁻²).
        restitution: normal restitution α, in (0, 1].
        kernel: the pressure kernel, ``"elastic"`` (Henderson's T H(n), as
            Cattuto et al.) or ``"enskog"`` (the inelastic Enskog pressure).
        gamma: bath intensity Γ (e0/t0); F·D/T0 does not depend on it.
        cutoff_scale: multiplies the cutoff k_c = 2π/max(d, l0).

    Returns:
        ``ForcePrediction(full, k2)``: F2·D/T0 (dimensionless, T0 the
        mean-field temperature) from the full structure factors and from
        their k⁻² part, float64 arrays shaped like ``separations``.
    """
    shape, flat = _flat(separations)
    full, k2 = _casimir.force(
        float(box),
        float(diameter),
        flat,
        float(density),
        float(restitution),
        str(kernel),
        float(gamma),
        float(cutoff_scale),
    )
    return ForcePrediction(full.reshape(shape), k2.reshape(shape))


def force_boundary(
    box: float,
    diameter: float,
    separations: ArrayLike,
    density: float = 0.366,
    restitution: float = 0.8,
    kernel: str = "elastic",
    gamma: float = 1.0,
    spacing: float = 1.0,
    wall: str = "no-slip",
    threads: int | None = None,
) -> NDArray[np.float64]:
    """The boundary theory's force F2·D/T0: the linearised hydrodynamics
    solved on a grid of the box with the intruders as no-flux, no-slip
    discs, as ``casimir theory force --method boundary`` computes it
    (docs/model.md, section 11). About a core-minute a separation at
    L = 60 d and spacing 1 d.

    Args:
        box: box side L (d), > 2D, a whole number of ``spacing``.
        diameter: intruder diameter D (d).
        separations: centre-to-centre separations R (d), each in (D, L − D)
            and a whole number of ``spacing``; a number or an array.
        density: grain number density n (d⁻²).
        restitution: normal restitution α, in (0, 1].
        kernel: ``"elastic"`` or ``"enskog"`` (as in :func:`force`).
        gamma: bath intensity Γ (e0/t0); F·D/T0 does not depend on it.
        spacing: grid spacing h (d).
        wall: ``"no-slip"`` (u = 0 on the discs) or ``"slip"`` (only
            u·n = 0 on the grid's staircase, which still holds the flow
            back); ``"free-slip"`` (cut cells) is for
            :func:`force_momentum` alone.
        threads: threads to use (default: every core the process may use).

    Returns:
        F2·D/T0 (dimensionless), a float64 array shaped like ``separations``.
    """
    shape, flat = _flat(separations)
    out = _casimir.force_boundary(
        float(box),
        float(diameter),
        flat,
        float(density),
        float(restitution),
        str(kernel),
        float(gamma),
        float(spacing),
        str(wall),
        _threads(threads),
    )
    return out.reshape(shape)


def force_momentum(
    box: float,
    diameter: float,
    separations: ArrayLike,
    density: float = 0.366,
    restitution: float = 0.8,
    gamma: float = 1.0,
    spacing: float = 1.0,
    wall: str = "no-slip",
    duration: float = 4000.0,
    control: str = "symmetric",
    seed: int = 2026,
    advection: bool = False,
    threads: int | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The momentum balance's force F2·D/T0 and its standard error: the
    Reynolds stress of the boundary theory's grid, sampled, acting on a
    mean state that balances momentum, as ``casimir theory force --method
    momentum`` computes it (docs/model.md, section 11). About 16
    core-minutes a separation at L = 60 d with the default ``duration``,
    four separations sharing the control.

    Args:
        box: box side L (d), > 2D, a whole number of ``spacing``.
        diameter: intruder diameter D (d).
        separations: centre-to-centre separations R (d), each in (D, L − D)
            and a whole number of ``spacing``; a number or an array.
        density: grain number density n (d⁻²).
        restitution: normal restitution α, in (0, 1].
        gamma: bath intensity Γ (e0/t0).
        spacing: grid spacing h (d).
        wall: ``"no-slip"``, ``"slip"`` (as in :func:`force_boundary`) or
            ``"free-slip"``: u·n = 0 on cut cells with a traction-free wall,
            which converges on the free slip of a smooth disc.
        duration: sampled time (t0) of each of the 4 replicas of the
            bath's part; the internal noise's part samples 2 of half of it.
        control: ``"symmetric"`` subtracts the regression on the same box
            with the intruders L/2 apart, sampled on the same noise, whose
            force vanishes by symmetry (one more grid for all the
            separations, a smaller error; L/(2 spacing) must be whole);
            ``"none"`` the plain mean.
        seed: seed of the noise.
        advection: let the bath's flow advect its own momentum, −∇·(u u),
            while it is sampled (``--advection``).
        threads: threads to use (default: every core the process may use).

    Returns:
        (F2·D/T0, its standard error), float64 arrays shaped like
        ``separations``.
    """
    shape, flat = _flat(separations)
    mean, stderr = _casimir.force_momentum(
        float(box),
        float(diameter),
        flat,
        float(density),
        float(restitution),
        float(gamma),
        float(spacing),
        str(wall),
        float(duration),
        str(control),
        int(seed),
        bool(advection),
        _threads(threads),
    )
    return mean.reshape(shape), stderr.reshape(shape)


def force_layers(
    box: float,
    diameter: float,
    separations: ArrayLike,
    intruder_restitution: float = 0.8,
    density: float = 0.366,
    restitution: float = 0.8,
    gamma: float = 1.0,
    spacing: float = 1.0,
    wall: str = "free-slip",
    duration: float = 4000.0,
    control: str = "symmetric",
    seed: int = 2026,
    advection: bool = True,
    threads: int | None = None,
) -> dict[str, NDArray[np.float64]]:
    """The momentum balance with the bath's fluctuations on the cold layers
    of heat-sinking intruders, beside the adiabatic one on the same noise,
    as ``casimir theory force --method momentum --intruder-restitution``
    computes it (docs/model.md, section 11, "Fluctuations on the cold
    layers"). The bath's part costs about three times what it costs in
    :func:`force_momentum`.

    Args:
        box, diameter, separations, density, restitution, gamma, spacing,
            wall, duration, control, seed, advection, threads: as for
            :func:`force_momentum` (here the free-slip cut cells and the
            advection by default, the force table's settings).
        intruder_restitution: grain–intruder restitution α_w, in (0, 1]:
            the kinetic sink (1 − α_w²) p √(T_w/2πm) that makes the layers.

    Returns:
        {"force_momentum", "force_momentum_stderr", "force_layers",
        "force_layers_stderr", "layers_shift", "layers_shift_stderr"}:
        float64 arrays shaped like ``separations``, F2·D/T0 (dimensionless)
        adiabatic and on the layers, and the layers' shift of the bath's
        part (layered less adiabatic, batch by batch on the same noise).
    """
    shape, flat = _flat(separations)
    cols = _casimir.force_layers(
        float(box),
        float(diameter),
        flat,
        float(density),
        float(restitution),
        float(gamma),
        float(spacing),
        str(wall),
        float(duration),
        str(control),
        int(seed),
        bool(advection),
        float(intruder_restitution),
        _threads(threads),
    )
    names = [
        "force_momentum",
        "force_momentum_stderr",
        "force_layers",
        "force_layers_stderr",
        "layers_shift",
        "layers_shift_stderr",
    ]
    return {name: c.reshape(shape) for name, c in zip(names, cols)}


def drift(
    box: float,
    diameter: float,
    separations: ArrayLike,
    density: float = 0.366,
    restitution: float = 0.8,
    gamma: float = 1.0,
    spacing: float = 1.0,
    wall: str = "no-slip",
    inertia: bool = False,
    hermite: int = 4,
) -> dict[str, NDArray[np.float64]]:
    """The fluid's centre-of-mass drift past the fixed pair, as ``casimir
    theory drift`` computes it (docs/model.md, section 11, "The drift in
    the theory"): the pair's Stokes drags, the drift energy the bath drives
    against them, and the drift's quasi-static share of the force. Seconds
    a separation at L = 60 d.

    Args:
        box, diameter, separations, density, restitution, gamma, spacing:
            as for :func:`force_boundary`.
        wall: ``"no-slip"``, ``"slip"`` or ``"free-slip"`` (cut cells).
        inertia: also the share with the drift flow's inertia, as
            ``--inertia`` (docs/model.md, "The drift's inertia"; about 30 s
            a separation at L = 60 d, h = 1 d, no slip).
        hermite: Gauss–Hermite points in each component of the drift for
            ``inertia``, 3 or 4 (``--hermite``).

    Returns:
        {"drag_x", "drag_y", "drift_energy", "share_along", "share_across",
        "drift_share"}: float64 arrays shaped like ``separations``; the
        drags along and across the line of centres (m/t0), ½ m⟨U²⟩ a grain
        (e0), and F·D/T0 (dimensionless) of the drift along the line,
        across it and both. With ``inertia`` also "share_inertial" (F·D/T0
        over the drift the inertial drag holds), "drift_energy_inertial"
        (e0 a grain), "drag_ratio_along", "drag_ratio_across" (the drag
        with inertia over the Stokes drag, as the drift's energy balance
        weighs it) and "share_inertial_stokes_drift" (F·D/T0 over the
        Stokes drag's drift).
    """
    shape, flat = _flat(separations)
    cols = _casimir.drift(
        float(box),
        float(diameter),
        flat,
        float(density),
        float(restitution),
        float(gamma),
        float(spacing),
        str(wall),
        int(hermite) if inertia else None,
    )
    names = ["drag_x", "drag_y", "drift_energy", "share_along", "share_across", "drift_share"]
    if inertia:
        names += [
            "share_inertial",
            "drift_energy_inertial",
            "drag_ratio_along",
            "drag_ratio_across",
            "share_inertial_stokes_drift",
        ]
    return {name: c.reshape(shape) for name, c in zip(names, cols)}


def force_drift_free(
    box: float,
    diameter: float,
    separations: ArrayLike,
    density: float = 0.366,
    restitution: float = 0.8,
    gamma: float = 1.0,
    spacing: float = 1.0,
    wall: str = "free-slip",
    duration: float = 4000.0,
    control: str = "symmetric",
    seed: int = 2026,
    advection: bool = True,
    threads: int | None = None,
) -> dict[str, NDArray[np.float64]]:
    """The momentum balance sampled again with the fluid's centre-of-mass
    velocity removed after every step (the theory's twin of the scene key
    ``bath.remove_drift``), beside the plain one on the same noise, as
    ``casimir theory force --method momentum --remove-drift`` computes it
    (docs/model.md, section 11, "The centre-of-mass drift's share of the
    force"). It costs about twice what :func:`force_momentum` costs.

    Args:
        box, diameter, separations, density, restitution, gamma, spacing,
            wall, duration, control, seed, advection, threads: as for
            :func:`force_momentum` (here the free-slip cut cells and the
            advection by default, the force table's settings).

    Returns:
        {"force_momentum", "force_momentum_stderr", "force_drift_free",
        "force_drift_free_stderr", "drift_share", "drift_share_stderr"}:
        float64 arrays shaped like ``separations``, F2·D/T0 (dimensionless)
        with and without the drift, and the drift's share (plain less
        drift-free, batch by batch on the same noise).
    """
    shape, flat = _flat(separations)
    cols = _casimir.force_drift_free(
        float(box),
        float(diameter),
        flat,
        float(density),
        float(restitution),
        float(gamma),
        float(spacing),
        str(wall),
        float(duration),
        str(control),
        int(seed),
        bool(advection),
        _threads(threads),
    )
    names = [
        "force_momentum",
        "force_momentum_stderr",
        "force_drift_free",
        "force_drift_free_stderr",
        "drift_share",
        "drift_share_stderr",
    ]
    return {name: c.reshape(shape) for name, c in zip(names, cols)}


def structure(
    k: ArrayLike,
    density: float = 0.366,
    restitution: float = 0.8,
    gamma: float = 1.0,
) -> dict[str, NDArray[np.float64]]:
    """The equal-time structure factors of fluctuating hydrodynamics at |k|,
    as ``casimir theory structure`` computes them.

    Args:
        k: wavenumbers |k| (d⁻¹), each > 0; a number or an array of any shape.
        density: grain number density n (d⁻²).
        restitution: normal restitution α, in (0, 1].
        gamma: bath intensity Γ (e0/t0).

    Returns:
        {"k", "S_nn", "S_nT", "S_TT", "S_ll", "S_tt"}: float64 arrays shaped
        like ``k``: k (d⁻¹), S_nn (d⁻²), S_nT (e0), S_TT (e0² d²), and the
        longitudinal and transverse velocity structure factors S_ll, S_tt
        (e0 d²/m), the columns of structure.csv's theory.
    """
    kk = np.asarray(k, dtype=np.float64)
    flat = np.ascontiguousarray(kk.reshape(-1))
    cols = _casimir.structure(flat, float(density), float(restitution), float(gamma))
    names = ["S_nn", "S_nT", "S_TT", "S_ll", "S_tt"]
    out = {"k": kk.copy()}
    out.update({name: c.reshape(kk.shape) for name, c in zip(names, cols)})
    return out


class ColdLayers(NamedTuple):
    """The first-order cold layers of two heat-sinking intruders, on the
    fluid cells of the grid (docs/model.md, section 11, "The cold layers").
    """

    #: Cell centres x (d).
    x: NDArray[np.float64]
    #: Cell centres y (d).
    y: NDArray[np.float64]
    #: The fraction of each cell outside the intruders' circles of closest approach.
    free_fraction: NDArray[np.float64]
    #: δn̄ (d⁻²) about the mean-field density.
    delta_density: NDArray[np.float64]
    #: δT̄ (e0) about the mean-field temperature T0.
    delta_temperature: NDArray[np.float64]
    #: The heat flux into the walls per unit length (e0 d⁻¹ t0⁻¹), its mean over the wall.
    flux: float
    #: The intruders' wall length on the grid (d).
    wall_length: float
    #: T0 plus the wall cells' mean δT̄ (e0).
    wall_temperature: float
    #: The fluid's mean δT̄ (e0): the shift of all grains' mean temperature.
    mean_shift: float


def cold_layers(
    box: float,
    separation: float,
    diameter: float = 8.0,
    spacing: float = 0.5,
    density: float = 0.366,
    restitution: float = 0.8,
    gamma: float = 1.0,
    intruder_restitution: float | None = None,
    sink: float | None = None,
) -> ColdLayers:
    """The colder, denser layers that inelastic intruders make around them
    in the mean state, to first order in their heat sink, as ``casimir
    theory layers`` computes them (cut cells; docs/cold-layers.md measures
    them). A second or so at L = 60 d and spacing 0.5 d.

    Args:
        box: box side L (d), a whole number of ``spacing``.
        separation: centre distance R (d) of the two intruders along x, a
            whole number of ``spacing``, leaving fluid between them.
        diameter: intruder diameter D (d).
        spacing: grid spacing h (d).
        density: grain number density n (d⁻²).
        restitution: the grains' normal restitution α, in (0, 1).
        gamma: bath intensity Γ (e0/t0).
        intruder_restitution: grain–intruder restitution α_w of the kinetic
            sink (1 − α_w²) p √(T_w/2πm), in (0, 1] (default: ``restitution``).
        sink: a given flux q ≥ 0 (e0 d⁻¹ t0⁻¹) in place of the kinetic one.

    Returns:
        A :class:`ColdLayers`.
    """
    cols, (flux, wall_length, wall_temperature, mean_shift) = _casimir.cold_layers(
        float(box),
        float(diameter),
        float(separation),
        float(density),
        float(restitution),
        float(gamma),
        float(spacing),
        None if intruder_restitution is None else float(intruder_restitution),
        None if sink is None else float(sink),
    )
    return ColdLayers(*cols, flux, wall_length, wall_temperature, mean_shift)
