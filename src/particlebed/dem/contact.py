"""Contact laws as whole plug-ins (as LIGGGHTS' normal_model_*.h and cohesion_model_*.h).

:data:`CONTACT_LAWS` names them; ``PackingConfig.contact_law`` (``[dem] contact_law``,
``particlebed pack --contact-law``) chooses one. A law is one module that provides:

``HISTORY``
    how many floats of history the law keeps per contact (a pair, or a particle on a wall;
    3 for a shear displacement vector), an int that the kernels compile in. The engine stores
    them, zeroes them when a contact opens and carries them through neighbour-list rebuilds.
    A pair's history is stored for the lower index, so it changes sign when the pair's order
    flips; a law with a float that does not (a largest overlap, say) says so in
    ``HISTORY_FLIP`` (optional: one factor per float, -1.0 for a quantity of i relative to j,
    1.0 for a symmetric one; all -1.0 if absent).
``ROLLING``
    whether ``law`` returns a rolling-resistance torque; without, ``rolling_friction`` > 0 is
    refused (:class:`~particlebed.dem.config.PackingConfig`).
``COHESION``
    whether it reads the cohesion settings (``cohesion_a``, ``cohesion_b``, ``cohesion_rule``,
    ``wall_cohesion``); without, the pour reports a cohesion energy density of 0.
``parameters(config, material, wall=False) -> np.ndarray``
    its constants for particle pairs, or with ``wall`` for a particle on a wall, from the
    :class:`PackingConfig` and the :class:`~particlebed.physics.solid.SolidMaterial`.
``law(delta, dist, dist2, ri, rj, reff, meff, vn, vtx, vty, vtz, nx, ny, nz, hist, row, dt,
p) -> (fn, ftx, fty, ftz, roll)``
    a numba function, ``@njit(**JIT)`` (``dem/_numba.py``) as its helpers: the force loop
    inlines it (``kernels.apply_law``) and LLVM its helpers. It is called for every touching
    pair and wall contact with the overlap ``delta`` (m), the centre distance ``dist`` (m; to
    the plane for a wall) and its square ``dist2``, the radii ``ri``, ``rj`` (m; ``rj`` = 0
    for a wall), the effective radius ``reff`` (m) and mass ``meff`` (kg), the normal
    relative velocity ``vn`` (m/s, < 0 when approaching), the relative tangential velocity
    ``vt`` (m/s) at the contact, the unit normal n from j to i, the contact's history
    ``hist[row, :HISTORY]`` (its own to update in place), the time step ``dt`` (s) and its
    constants ``p``. It returns the normal force along n (N, > 0 repulsive, cohesion
    included), the tangential force on i (N) and the magnitude of the rolling-resistance
    torque (N m, 0 for none), which the engine applies between particles against their
    relative rotation (walls get none, as before).

The engine does the geometry, the kinematics and the torques of the tangential force. A new
law is one module and one line in :data:`CONTACT_LAWS`; docs/dem.md, "Contact laws".
"""

from types import ModuleType

import numpy as np

from particlebed.dem import contact_hertz, contact_hertz_sjkr, contact_linear
from particlebed.errors import ParameterError, did_you_mean

#: The law of ``PackingConfig()``: pours with it keep the keys and fingerprints they had
#: before the law could be chosen.
DEFAULT_CONTACT_LAW = "hertz_sjkr"

#: The contact laws by name (``PackingConfig.contact_law``).
CONTACT_LAWS: dict[str, ModuleType] = {
    "hertz_sjkr": contact_hertz_sjkr,  # Hertz-Mindlin + SJKR cohesion, the paper's (default)
    "hertz": contact_hertz,  # Hertz-Mindlin without cohesion
    "linear": contact_linear,  # linear spring-dashpot (LIGGGHTS hooke)
}


def get_contact_law(name: str) -> ModuleType:
    """The contact-law module called ``name`` (a key of :data:`CONTACT_LAWS`)."""
    if name not in CONTACT_LAWS:
        raise ParameterError(
            "contact_law", name, " or ".join(CONTACT_LAWS) + did_you_mean(name, CONTACT_LAWS)
        )
    return CONTACT_LAWS[name]


def history_flip(law: ModuleType) -> np.ndarray:
    """The factor of each history float of ``law`` when a pair's order flips (``HISTORY_FLIP``,
    -1.0 for every float if the law does not say)."""
    flip = np.asarray(getattr(law, "HISTORY_FLIP", (-1.0,) * law.HISTORY), dtype=float)
    if flip.shape != (law.HISTORY,):
        raise ValueError(f"{law.__name__}: HISTORY_FLIP needs {law.HISTORY} entries")
    return flip
