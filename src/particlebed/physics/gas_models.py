"""Gas models: how the pore gas conducts, as objects that the FEM cube and the network share.

A gas model answers, for the gas conductivity k_g (W/m K) and the temperature-jump distance
g = k_g R_K (m, or any length unit used consistently) of one condition:

- :attr:`GasModel.interface_jump`: whether every gas-solid interface carries the Kapitza
  resistance R_K (then the gas itself conducts with its bulk k_g) or not (then the
  rarefaction is inside the gas conductivity, :meth:`GasModel.element_conductivity`);
- :meth:`GasModel.element_conductivity`: the conductivity of gas at a point whose local pore
  size is l (the FEM's gas tetrahedra);
- :meth:`GasModel.film_length`: the thermal length of a gas layer of width w through a pore
  of size l, such that k_g / length is its conductance per area (the network's outer film);
- :meth:`GasModel.gap_jump_distance`: the g_gap of the model's law for a thin parallel gap,
  k_g / (delta + 2 g_gap) (the subgrid caps and the network's near-contact film, whose
  closed forms assume this law); g itself for the built-in models, which both give
  ``rarefaction.parallel_plate_conductance`` across a gap;
- :meth:`GasModel.matrix_factor`: the reduction l / (l + 2 g) of the network's gas matrix.

The models are registered by name in :data:`GAS_MODELS`; ``physics/rarefaction.py`` has the
physics behind the two built-in ones and the closed-form references they are tested against.
A new model is one module with a subclass of :class:`GasModel` and one line
``GAS_MODELS["name"] = MyModel()`` (docs/architecture.md has a worked example).
"""

from dataclasses import dataclass

import numpy as np

from particlebed.errors import ParameterError


@dataclass(frozen=True)
class GasModel:
    """Base of the gas models (see the module docstring). Subclasses override
    :meth:`element_conductivity` and :meth:`film_length`, and set ``interface_jump``."""

    name: str = "base"
    #: one line for ``--gas-model``'s help
    help: str = ""
    #: True: a Kapitza resistance R_K = g / k_g on every gas-solid interface, bulk k_g inside
    interface_jump: bool = False

    def element_conductivity(self, k_g: float, pore_size, jump_distance):
        """Conductivity (W/m K) of gas at points of pore size ``pore_size`` (same length unit
        as ``jump_distance``)."""
        raise NotImplementedError

    def film_length(self, width, pore_size, jump_distance):
        """Thermal length of a gas layer of ``width`` through a pore of ``pore_size``: its
        conductance per area is k_g / length (same length unit throughout)."""
        raise NotImplementedError

    def gap_jump_distance(self, jump_distance):
        """g_gap of the thin-gap law k_g / (delta + 2 g_gap): ``jump_distance`` itself (the
        temperature-jump solution, right at every Knudsen number across a parallel gap)."""
        return jump_distance

    def matrix_factor(self, pore_size, jump_distance):
        """k_g,eff / k_g of gas that runs through connected pore space of size ``pore_size``:
        l / (l + 2 g) (in the jump model such a path crosses two interfaces too)."""
        return pore_size / (pore_size + 2.0 * jump_distance)


@dataclass(frozen=True)
class KnudsenGas(GasModel):
    """Every gas point at k_g / (1 + 2 g / l), no interface jump (``physics/rarefaction.py``):
    right from continuum to free-molecular flow."""

    name: str = "knudsen"
    help: str = (
        "knudsen (default; k_g / (1 + 2 g / l) with the local pore size l, right from "
        "continuum to free-molecular flow)"
    )
    interface_jump: bool = False

    def element_conductivity(self, k_g, pore_size, jump_distance):
        return k_g / (1.0 + 2.0 * jump_distance / pore_size)

    def film_length(self, width, pore_size, jump_distance):
        return width * (1.0 + 2.0 * jump_distance / pore_size)


@dataclass(frozen=True)
class JumpGas(GasModel):
    """The paper's: bulk k_g in the gas and the Kapitza resistance on every interface."""

    name: str = "jump"
    help: str = "jump (the paper's: bulk k_g and the Kapitza resistance on every interface)"
    interface_jump: bool = True

    def element_conductivity(self, k_g, pore_size, jump_distance):
        return k_g * np.ones_like(np.asarray(pore_size, float))

    def film_length(self, width, pore_size, jump_distance):
        return width + 2.0 * jump_distance


#: The gas models by name (``--gas-model``, ``gas_model`` of the configs); the first is the
#: default.
GAS_MODELS: dict[str, GasModel] = {"knudsen": KnudsenGas(), "jump": JumpGas()}
#: The default gas model's name, and the model (the default of every function that takes one).
DEFAULT_GAS_MODEL = "knudsen"
KNUDSEN = GAS_MODELS[DEFAULT_GAS_MODEL]


def gas_model_help() -> str:
    """The help text of ``--gas-model``, from the registered models."""
    return "gas in the pores: " + "; or ".join(m.help or m.name for m in GAS_MODELS.values())


def get_gas_model(model: "str | GasModel") -> GasModel:
    """The registered model called ``model`` (a :class:`GasModel` is returned as it is);
    a one-line :class:`ParameterError` for an unknown name."""
    if isinstance(model, GasModel):
        return model
    if not isinstance(model, str) or model not in GAS_MODELS:
        raise ParameterError("gas_model", model, "one of " + ", ".join(GAS_MODELS))
    return GAS_MODELS[model]
