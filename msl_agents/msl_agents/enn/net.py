"""The evolved feed-forward network (ENN) of §5.4 / §6.2, batched (pure numpy).

Architecture (thesis: 5 inputs, 20 hidden, 2 outputs, sigmoid everywhere,
weights in [-1, 1]): ``F`` inputs -> ``H`` = 20 sigmoid hidden units -> 2
sigmoid outputs, biases on both layers. With the thesis's 5 inputs that is
5·20 + 20 + 20·2 + 2 = 162 numbers.

Flat weight layout (the chromosome NSGA-II evolves and the policy file
stores), ``D = F·H + H + H·O + O``::

    [ W1 (F, H) row-major | b1 (H) | W2 (H, O) row-major | b2 (O) ]

so ``hidden = sigmoid(x @ W1 + b1)``, ``out = sigmoid(hidden @ W2 + b2)``.

Output mappings (:func:`outputs_to_command`, versioned by name in the policy
file, documented in docs/agents.md):

``thrust2_fixed`` (the first round's, policy format 1):

* output 0 drives the thrust (§5.3.3): thrust 2 (3 × thrust 1) when it is
  above 0.5, else thrust 1; the robot always moves forward, as the thesis's
  robots do (obstacle avoidance aborts moves into walls, §5.2.5);
* output 1 drives the yaw: ω = (2·o1 − 1)·max_omega, i.e. a turn of up to
  one turn step (0.1 rad per 0.1 s tick) either way. The thesis turns by
  exactly ±0.1 rad; a continuous turn keeps the same limit and lets the
  network steer smoothly (straight ahead at o1 = 0.5).

``turn_slowdown`` (policy format 2): the same thrust choice and yaw, but the
forward speed drops with the turn, ``v = thrust · (1 − 0.9·|2·o1 − 1|)``, so
a full-lock turn at thrust 1 has a radius of about 0.05 m (thrust 1 /
max_omega · 0.1) instead of 0.5 m: the robot can take a 1-cell corridor's
corner or a doorway, and it still never stops or reverses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["OUTPUT_MAPPINGS", "Arch", "forward", "outputs_to_command", "sigmoid"]


@dataclass(frozen=True)
class Arch:
    """Layer sizes of the network; ``n_inputs`` comes from the input spec."""

    n_inputs: int = 5
    n_hidden: int = 20
    n_outputs: int = 2
    #: Bounds of every weight and bias (§5.4: "within the bounds of [-1, 1]").
    bound: float = 1.0

    def __post_init__(self) -> None:
        for name in ("n_inputs", "n_hidden", "n_outputs"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if not self.bound > 0:
            raise ValueError(f"bound must be > 0, got {self.bound}")

    @property
    def n_params(self) -> int:
        """D, the length of the flat weight vector."""
        f, h, o = self.n_inputs, self.n_hidden, self.n_outputs
        return f * h + h + h * o + o

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Split flat weights ``(P, D)`` into W1 (P, F, H), b1 (P, H), W2 (P, H, O), b2 (P, O)."""
        w = np.asarray(w, dtype=float)
        if w.ndim != 2 or w.shape[1] != self.n_params:
            raise ValueError(f"weights must have shape (P, {self.n_params}), got {w.shape}")
        f, h, o = self.n_inputs, self.n_hidden, self.n_outputs
        p = w.shape[0]
        i = 0
        w1 = w[:, i : i + f * h].reshape(p, f, h)
        i += f * h
        b1 = w[:, i : i + h]
        i += h
        w2 = w[:, i : i + h * o].reshape(p, h, o)
        i += h * o
        b2 = w[:, i : i + o]
        return w1, b1, w2, b2


def sigmoid(z: np.ndarray) -> np.ndarray:
    """Logistic function 1 / (1 + e^-z), overflow-safe."""
    return 0.5 * (1.0 + np.tanh(0.5 * z))


def forward(arch: Arch, weights: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Outputs of P networks on their inputs, in one call.

    Args:
        arch: the layer sizes.
        weights: ``(P, D)`` flat weights (or ``(D,)`` for one network).
        x: ``(P, ..., F)`` inputs, any number of batch axes after P (worlds,
            robots); with ``(D,)`` weights, ``(..., F)``.

    Returns:
        ``(P, ..., O)`` outputs in (0, 1) (``(..., O)`` for ``(D,)`` weights).
    """
    w = np.asarray(weights, dtype=float)
    single = w.ndim == 1
    if single:
        w = w[None]
        x = np.asarray(x, dtype=float)[None]
    x = np.asarray(x, dtype=float)
    if x.shape[0] != w.shape[0] or x.shape[-1] != arch.n_inputs:
        raise ValueError(
            f"inputs of shape {x.shape} do not fit {w.shape[0]} networks with "
            f"{arch.n_inputs} inputs"
        )
    w1, b1, w2, b2 = arch.unpack(w)
    p = x.shape[0]
    mid = x.shape[1:-1]
    xf = x.reshape(p, -1, arch.n_inputs)  # (P, N, F)
    hid = sigmoid(np.matmul(xf, w1) + b1[:, None, :])  # (P, N, H)
    out = sigmoid(np.matmul(hid, w2) + b2[:, None, :])  # (P, N, O)
    out = out.reshape((p, *mid, arch.n_outputs))
    return out[0] if single else out


#: Output mappings by name (policy files name theirs); see the module doc.
OUTPUT_MAPPINGS: dict[str, str] = {
    "thrust2_fixed": "thrust: o0 > 0.5 -> thrust2 else thrust1; yaw: (2*o1 - 1)*max_omega",
    "turn_slowdown": "thrust: o0 > 0.5 -> thrust2 else thrust1, times (1 - 0.9*|2*o1 - 1|); "
                     "yaw: (2*o1 - 1)*max_omega",
}
TURN_SLOWDOWN = 0.9


def outputs_to_command(
    out: np.ndarray, thrust1: float, thrust2: float, max_omega: float,
    mapping: str = "thrust2_fixed",
) -> np.ndarray:
    """Map outputs ``(..., 2)`` in (0, 1) to commands ``(..., 2)``: v (m/s), ω (rad/s).

    ``thrust2_fixed``: v = thrust2 if out[..., 0] > 0.5 else thrust1;
    ``turn_slowdown``: that v times (1 − 0.9·|u|); both ω = u·max_omega with
    u = 2·out[..., 1] − 1.
    """
    if mapping not in OUTPUT_MAPPINGS:
        raise ValueError(f"unknown output mapping {mapping!r}; known: {', '.join(OUTPUT_MAPPINGS)}")
    u = 2.0 * out[..., 1] - 1.0
    v = np.where(out[..., 0] > 0.5, thrust2, thrust1)
    if mapping == "turn_slowdown":
        v = v * (1.0 - TURN_SLOWDOWN * np.abs(u))
    cmd = np.empty((*u.shape, 2))
    cmd[..., 0], cmd[..., 1] = v, u * max_omega
    return cmd
