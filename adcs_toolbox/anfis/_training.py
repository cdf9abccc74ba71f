"""Training loops: Jang's hybrid rule, variable-projection L-BFGS, pure gradient descent.

In the hybrid scheme the consequents are the least-squares solution for the current
premises, so the training error is a function of the premises alone; by the envelope
theorem its gradient is the premise gradient with the consequents held fixed. Jang's
rule takes normalised steepest-descent steps on it; ``optimizer="lbfgs"`` hands the same
function and gradient to L-BFGS-B (Golub–Pereyra variable projection), which needs far
fewer epochs for the same error.

Every evaluation is two passes over the samples (:mod:`._core`): a forward pass that
accumulates the normal equations of the consequents, then, after their solution, a pass
for the error and the premise gradient. Consequents are ``(R, q, k)``, on the
structure's terms only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
from threadpoolctl import threadpool_limits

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


def evaluate(data: _core.Samples, premises, st, ridge) -> tuple:
    """Least-squares consequents for ``premises`` and the gradient there: ``(θ, gradient, mse)``."""
    gram = _core.normal_equations(data, premises, st)
    theta = _core.least_squares(data, gram, st, ridge)
    grad, mse = _core.gradient_pass(data, premises, theta, st)
    return theta, grad, mse


class _Keeper:
    """Tracks errors and keeps the model with the best checking (or training) error."""

    def __init__(self, result: TrainingResult, validation: _core.Samples | None, st):
        self.result, self.validation, self.st = result, validation, st
        self.best = np.inf

    def record(self, train_rmse, premises, consequents) -> None:
        r = self.result
        r.train_error.append(train_rmse)
        score = train_rmse
        if self.validation is not None:
            sse = _core.sum_squared_error(self.validation, premises, consequents, self.st)
            score = float(np.sqrt(sse / self.validation.n))
            r.validation_error.append(score)
        if score < self.best or self.validation is None:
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
    """Train premises (and consequents ``(R, q, k)``); returns a :class:`TrainingResult`."""
    result = TrainingResult(premises, None, 0)
    validation = None if x_val is None else _core.Samples(x_val, y_val, st)
    keeper = _Keeper(result, validation, st)
    data = _core.Samples(x, y, st)
    scale = st.param_scale()
    mf_scale = st.input_range[st.mf_input]
    # one BLAS thread: the passes make many small products (blocks of _core.BLOCK rows), which
    # OpenBLAS would split over threads that, on shared cores, wait for each other (5x slower)
    with threadpool_limits(limits=1, user_api="blas"):
        if learning == "hybrid" and optimizer == "lbfgs":
            _lbfgs(data, premises, st, keeper, epochs, ridge, goal, scale, mf_scale)
        elif learning == "hybrid":
            _hybrid(data, premises, st, keeper, epochs, step, ridge, goal, scale, mf_scale)
        else:
            _gradient(data, premises, st, keeper, epochs, step, ridge, goal, scale, mf_scale)
    return result


def _hybrid(data, premises, st, keeper, epochs, kappa, ridge, goal, scale, mf_scale):
    """Jang's hybrid rule: least squares in the forward pass, a normalised premise step in the backward pass."""
    errors = keeper.result.train_error
    for epoch in range(epochs + 1):
        consequents, grad, mse = evaluate(data, premises, st, ridge)
        keeper.record(np.sqrt(mse), premises, consequents)
        if epoch == epochs or errors[-1] <= goal:
            return
        keeper.result.step_sizes.append(kappa)
        g = grad * scale  # steepest descent in range-normalised coordinates
        norm = np.sqrt(np.sum(g * g))
        if norm > 0:
            premises = st.family.project(premises - kappa * scale * g / norm, mf_scale)
        kappa = _jang_rule(kappa, errors)


def _gradient(data, premises, st, keeper, epochs, kappa, ridge, goal, scale, mf_scale):
    """Gradient descent on premises and consequents together (consequents start at the least squares)."""
    errors = keeper.result.train_error
    consequents = _core.least_squares(data, _core.normal_equations(data, premises, st), st, ridge)
    for epoch in range(epochs + 1):
        gram = _core.normal_equations(data, premises, st)
        grad, mse = _core.gradient_pass(data, premises, consequents, st)
        keeper.record(np.sqrt(mse), premises, consequents)
        if epoch == epochs or errors[-1] <= goal:
            return
        keeper.result.step_sizes.append(kappa)
        g = grad * scale
        theta = consequents.reshape(data.cols, -1)
        g_c = (2.0 / data.n) * (gram[: data.cols, : data.cols] @ theta - gram[: data.cols, data.cols :])  # Aᵀ(Aθ - y)
        norm = np.sqrt(np.sum(g * g) + np.sum(g_c * g_c))
        if norm > 0:
            premises = st.family.project(premises - kappa * scale * g / norm, mf_scale)
            consequents = consequents - kappa * (g_c / norm).reshape(consequents.shape)
        kappa = _jang_rule(kappa, errors)


class _GoalReached(Exception):
    pass


def _lbfgs(data, premises, st, keeper, epochs, ridge, goal, scale, mf_scale):
    shape = premises.shape
    low, high = st.family.bounds(shape, mf_scale)
    bounds = list(zip((low / scale).ravel(), (high / scale).ravel()))

    def unpack(z):
        # box constraints are L-BFGS-B bounds; project() then only restores corner order
        return st.family.project(z.reshape(shape) * scale, mf_scale)

    def objective(z):
        p = unpack(z)
        c, grad, mse = evaluate(data, p, st, ridge)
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
