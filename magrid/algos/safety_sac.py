"""Safety-SAC pieces: the Lagrange multiplier and the safety hinge (paper Algorithm 1).

PAPER-NOTES items 1 and 2: read literally, ``eps_c = 1`` with a sigmoid safety critic makes the hinge
``max(0, Q_c - eps_c)`` always 0, and the multiplier update ``lambda <- [lambda + eta max(0, .)]_+``
can only grow.  ``mode="paper"`` keeps the literal rules so their effect can be shown; the default
(``mode="normalised"``) trains ``Q_c`` on a normalised target so that it is a discounted *average*
cost in (0, 1), uses a threshold inside that range, and does signed dual ascent.
"""

from __future__ import annotations

import torch


class LagrangeMultiplier:
    """``lambda_c`` with its update rule, as a small object with ``state_dict`` (OmniSafe style)."""

    def __init__(
        self, init: float = 0.0, lr: float = 0.01, signed: bool = True, max_value: float = 100.0
    ) -> None:
        self.value = float(init)
        self.lr = lr
        self.signed = signed
        self.max_value = max_value

    def update(self, mean_qc: float, eps_c: float) -> float:
        """Algorithm 1: ``lambda <- [lambda + eta * L_co]_+``.

        Signed (default): ``L_co = mean Q_c - eps_c``, so lambda also shrinks when the constraint holds.
        Paper: ``L_co = max(0, mean Q_c - eps_c)``, which never shrinks it.
        """
        violation = mean_qc - eps_c
        step = violation if self.signed else max(0.0, violation)
        self.value = min(max(0.0, self.value + self.lr * step), self.max_value)
        return self.value

    def state_dict(self) -> dict[str, float | bool]:
        return {"value": self.value, "lr": self.lr, "signed": self.signed, "max_value": self.max_value}

    def load_state_dict(self, state: dict[str, float | bool]) -> None:
        self.value = float(state["value"])
        self.lr = float(state["lr"])
        self.signed = bool(state["signed"])
        self.max_value = float(state["max_value"])


def safety_hinge(qc: torch.Tensor, eps_c: float) -> torch.Tensor:
    """``max(0, Q_c - eps_c)`` (paper eq. Lpic), elementwise."""
    return torch.clamp(qc - eps_c, min=0.0)


def safety_target(
    cost_mean: torch.Tensor,
    cost_sum: torch.Tensor,
    discount: torch.Tensor,
    next_value: torch.Tensor,
    not_done: torch.Tensor,
    normalised: bool,
) -> torch.Tensor:
    """Target of the safety critic.

    Paper eq. yc: ``y_c = C + gamma E[Q_c(s', a')]`` (unbounded by the sigmoid's 1).
    Normalised: ``y_c = (1 - gamma) C + gamma E[Q_c(s', a')]``, a discounted average cost in (0, 1);
    with ``k`` grid steps per decision step ``gamma`` is ``gamma^k`` and ``C`` their mean.  A game over
    is an absorbing state of cost 1 (the worst violation, for ever), not a free one.
    """
    if normalised:
        return (1.0 - discount) * cost_mean + discount * (not_done * next_value + (1.0 - not_done))
    return cost_sum + discount * not_done * next_value
