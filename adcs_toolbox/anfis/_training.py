"""Training loops: Jang's hybrid rule, variable-projection L-BFGS, pure gradient descent.

In the hybrid scheme the consequents are the least-squares solution for the current
premises, so the training error is a function of the premises alone; by the envelope
theorem its gradient is the premise gradient with the consequents held fixed. Jang's
rule takes normalised steepest-descent steps on it; ``optimizer="lbfgs"`` hands the same
function and gradient to L-BFGS-B (Golub–Pereyra variable projection), which needs far
fewer epochs for the same error.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

from adcs_toolbox.anfis import _core

__all__ = ["TrainingResult", "train"]


@dataclass
class TrainingResult:
    """Parameters kept, and the history of the run."""

    premises: np.ndarray
    consequents: np.ndarray
    best_epoch: int
    train_error: list = field(default_factory=list)
    validation_error: list = field(default_factory=list)
    step_sizes: list = field(default_factory=list)


def lse(x, y, premises, st, ridge):
    """Least-squares consequents ``(R, d+1 or 1, k)`` for given premises."""
    _, w_bar = _core.forward(x, premises, st)
    theta = _core.solve_consequents(_core.design_matrix(x, w_bar, st.order), y, ridge)
    return theta.reshape(st.n_rules, -1, y.shape[1])


def rmse(x, y, premises, consequents, st) -> float:
    """Root of the mean (over samples) squared error summed over outputs."""
    _, w_bar = _core.forward(x, premises, st)
    pred = np.einsum("nr,nrk->nk", w_bar, _core.rule_outputs(x, consequents, st.order))
    return float(np.sqrt(np.mean(np.sum((pred - y) ** 2, axis=1))))


class _Keeper:
    """Tracks errors and keeps the model with the best checking (or training) error."""

    def __init__(self, result: TrainingResult, x_val, y_val, st):
        self.result, self.x_val, self.y_val, self.st = result, x_val, y_val, st
        self.best = np.inf

    def record(self, train_rmse, premises, consequents) -> None:
        r = self.result
        r.train_error.append(train_rmse)
        score = train_rmse
        if self.x_val is not None:
            score = rmse(self.x_val, self.y_val, premises, consequents, self.st)
            r.validation_error.append(score)
        if score < self.best or self.x_val is None:
            self.best = min(score, self.best)
            r.premises, r.consequents, r.best_epoch = premises.copy(), consequents.copy(), len(r.train_error) - 1


def _jang_rule(kappa: float, errors: list) -> float:
    """Jang (1993): +10 % after 4 straight reductions, -10 % after 2 up/down alternations."""
    if len(errors) >= 5:
        diffs = np.diff(errors[-5:])
        if np.all(diffs < 0):
            return kappa * 1.1
        signs = np.sign(diffs)
        if np.all(signs != 0) and np.all(signs[1:] == -signs[:-1]):
            return kappa * 0.9
    return kappa


def train(x, y, premises, st, *, epochs, step, ridge, goal, learning, optimizer, x_val=None, y_val=None):
    """Train premises (and consequents); returns a :class:`TrainingResult`."""
    result = TrainingResult(premises, None, 0)
    keeper = _Keeper(result, x_val, y_val, st)
    scale = st.param_scale()
    mf_scale = st.input_range[st.mf_input]
    if learning == "hybrid" and optimizer == "lbfgs":
        _lbfgs(x, y, premises, st, keeper, epochs, ridge, goal, scale, mf_scale)
    else:
        _steepest(x, y, premises, st, keeper, epochs, step, ridge, goal, learning == "hybrid", scale, mf_scale)
    return result


def _steepest(x, y, premises, st, keeper, epochs, kappa, ridge, goal, hybrid, scale, mf_scale):
    consequents = lse(x, y, premises, st, ridge)
    errors = keeper.result.train_error
    for epoch in range(epochs + 1):
        if hybrid:
            consequents = lse(x, y, premises, st, ridge)
        grad, mse, _ = _core.premise_gradient(x, y, premises, consequents, st)
        keeper.record(np.sqrt(mse), premises, consequents)
        if epoch == epochs or errors[-1] <= goal:
            return
        keeper.result.step_sizes.append(kappa)
        g = grad * scale  # steepest descent in range-normalised coordinates
        if hybrid:
            norm = np.sqrt(np.sum(g * g))
            if norm > 0:
                premises = st.family.project(premises - kappa * scale * g / norm, mf_scale)
        else:
            _, w_bar = _core.forward(x, premises, st)
            a = _core.design_matrix(x, w_bar, st.order)
            g_c = (2.0 / x.shape[0]) * (a.T @ (a @ consequents.reshape(a.shape[1], -1) - y))
            norm = np.sqrt(np.sum(g * g) + np.sum(g_c * g_c))
            if norm > 0:
                premises = st.family.project(premises - kappa * scale * g / norm, mf_scale)
                consequents = consequents - kappa * (g_c / norm).reshape(consequents.shape)
        kappa = _jang_rule(kappa, errors)


class _GoalReached(Exception):
    pass


def _lbfgs(x, y, premises, st, keeper, epochs, ridge, goal, scale, mf_scale):
    shape = premises.shape
    low, high = st.family.bounds(shape, mf_scale)
    bounds = list(zip((low / scale).ravel(), (high / scale).ravel()))

    def unpack(z):
        # box constraints are L-BFGS-B bounds; project() then only restores corner order
        return st.family.project(z.reshape(shape) * scale, mf_scale)

    def objective(z):
        p = unpack(z)
        c = lse(x, y, p, st, ridge)
        grad, mse, _ = _core.premise_gradient(x, y, p, c, st)
        objective.last = (p, c, mse)
        return mse, (grad * scale).ravel()

    def callback(z):
        p, c, mse = objective.last
        keeper.record(np.sqrt(mse), p, c)
        if np.sqrt(mse) <= goal:
            raise _GoalReached

    objective(premises.ravel() / scale.ravel())
    callback(None)
    if epochs == 0 or keeper.result.train_error[-1] <= goal:
        return
    try:
        scipy.optimize.minimize(
            objective,
            premises.ravel() / scale.ravel(),
            jac=True,
            method="L-BFGS-B",
            bounds=bounds,
            callback=callback,
            options={"maxiter": epochs, "ftol": 1e-15, "gtol": 1e-12},
        )
    except _GoalReached:
        pass
