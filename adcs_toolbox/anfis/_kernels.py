"""ANFIS inference of one input row as a numba kernel: layers 1-5 of a fitted system.

Private module of :mod:`adcs_toolbox.anfis`. :meth:`ANFISRegressor.kernel_parameters
<adcs_toolbox.anfis.ANFISRegressor.kernel_parameters>` flattens a fitted model into the
arrays these kernels read; blocks that run a model inside a simulation (the ANFIS
controllers and observer) call :func:`anfis_row` from their own per-run kernels, so the
Python and the compiled engine compute the same bits. ``ANFISRegressor.predict`` stays
vectorised numpy (BLAS products, pairwise sums): it agrees with these kernels to rounding
(about 1e-15 relative), not to the bit.

The layers (Jang 1993; the library's :mod:`adcs_toolbox.anfis._core`), for one input row
``x`` (d,), ``M`` membership functions (MFs), ``R`` rules, ``q`` consequent terms and
``k`` outputs:

1. ``log μ_m = log μ(x[mf_input[m]]; premises[m])`` for each MF, in the family's
   formula (:mod:`adcs_toolbox.anfis.membership`, the same expressions in the same
   order; piecewise-linear families floored at ``μ = 1e-16``); for ``family = MIXED``
   (a ``.fis`` file's families mixed, or any of MATLAB's evaluated-only sigmf, dsigmf,
   psigmf, zmf, smf, pimf of :mod:`adcs_toolbox.anfis.families`, not floored: ``μ = 0``
   is ``log μ = -inf``) each row of
   ``premises`` is ``[code, θ…]`` and names its own family;
2. ``log w_r = log c_r + log T_r(μ_{rule_mfs[r, 0]}, μ_{rule_mfs[r, 1]}, …)``: the
   rule's weight ``c_r`` times its AND or OR of its memberships, by the rule's operator
   ``rule_ops[r]`` (MATLAB's Fuzzy Logic Toolbox methods; Jang, Sun & Mizutani 1997,
   "Neuro-Fuzzy and Soft Computing", sections 2.5 and 4.4): ``prod`` (a sum of logs,
   Jang's ANFIS), ``min`` and ``max`` (the min or max of the logs, log being monotone),
   ``probor`` (``a + b - ab`` folded over the memberships, MATLAB's ``probor``; where the
   largest membership is below ``e^-700`` the sum of the memberships, equal to rounding,
   so that it cannot underflow to ``log 0``). A rule of a ``.fis`` file with "don't
   care" or NOT antecedents has ``SPECIAL`` added to its operator, and its entries of
   ``rule_mfs`` are :data:`DONT_CARE` (-1: the input takes no part, the operator's
   identity) or ``-2 - m`` (NOT MF ``m``: ``log(1 - μ_m)``). The operator ``NO_FIRE``
   marks the last rule of a ``.fis`` file's system: ``log w = 0`` where every other rule
   has ``w = 0``, else ``-inf``, with the constant consequent of the middle of each
   output's ``Range`` (MATLAB's ``evalfis`` where no rule fires);
3. ``w̄_r = exp(log w_r - max log w) / Σ_s exp(log w_s - max log w)`` (``wtaver``, a
   softmax that cannot underflow to 0/0), or ``w_r = exp(log w_r)`` (``wtsum``, MATLAB's
   weighted sum, not normalised);
4. ``f_{r,k} = Σ_i z_i θ[r, i, k]`` with the regressors ``z_i = x[term_inputs[i]]``,
   or 1 where ``term_inputs[i] = -1`` (the constant; a zero-order system has only it);
5. ``y_k = Σ_r w̄_r f_{r,k}``.

With every weight 1 (``log c_r = 0``), every rule ``prod`` and ``wtaver`` (what ``fit``
makes) the arithmetic is that of Jang's ANFIS alone: adding ``0.0`` changes no bit.

The kernels never raise: a vertical flank of a triangle or trapezoid (``a = b``) is a
step, as in MATLAB's trimf and trapmf; a zero denominator elsewhere (a zero-width
Gaussian) gives the IEEE result numpy gives (±inf or NaN), NaN inputs give NaN outputs.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from adcs_toolbox.anfis.families import FAMILY_ORDER
from adcs_toolbox.anfis.membership import _FLOOR as FLOOR  # the piecewise-linear families' floor on μ
from adcs_toolbox.anfis.membership import FAMILIES
from adcs_toolbox.core._kernels import kernel, row_kernel

__all__ = [
    "InferenceParameters",
    "FAMILY_CODES",
    "MIXED",
    "RULE_OP_CODES",
    "SPECIAL",
    "NO_FIRE",
    "DONT_CARE",
    "DEFUZZ_CODES",
    "LOG_PROBOR_SMALL",
    "log_memberships",
    "log_firing",
    "anfis_row",
    "anfis_rows",
]

GAUSS, GBELL, GAUSS2, TRAP, TRI = 0, 1, 2, 3, 4  # the trained families (FAMILIES), one per system or mixed
SIG, DSIG, PSIG, ZMF, SMF, PIMF = 5, 6, 7, 8, 9, 10  # the evaluated ones (EVALUATED_FAMILIES), only mixed
FAMILY_CODES = {name: FAMILY_ORDER.index(name) for name in FAMILIES}  # {"gauss": GAUSS, … "tri": TRI}
MIXED = len(FAMILY_ORDER)  # each row of the premises names its family: [code, θ…]
PROD, MIN, MAX, PROBOR = 0, 1, 2, 3  # a rule's operator on its memberships: AND by prod or min, OR by max or probor
RULE_OP_CODES = {"prod": PROD, "min": MIN, "max": MAX, "probor": PROBOR}
SPECIAL = 4  # added to a rule's operator: its rule_mfs hold don't-care (-1) or NOT (-2 - m) antecedents
NO_FIRE = 8  # the operator of a .fis system's "no rule fired" rule (module docstring, item 2)
DONT_CARE = -1  # an antecedent of rule_mfs that takes no part in its rule
WTAVER, WTSUM = 0, 1
DEFUZZ_CODES = {"wtaver": WTAVER, "wtsum": WTSUM}
LOG_PROBOR_SMALL = -700.0  # below this largest log μ, probor is the sum of the memberships (to rounding)


class InferenceParameters(NamedTuple):
    """A fitted system flattened for :func:`anfis_row`, in the order of its arguments after ``x``.

    Attributes
    ----------
    family : int
        Membership-function family, a value of :data:`FAMILY_CODES`, or :data:`MIXED`.
    mf_input : numpy.ndarray of int, shape (M,)
        Input read by each MF.
    premises : numpy.ndarray, shape (M, P)
        MF parameters, in the family's order (``MIXED``: ``[code, θ…]``).
    rule_mfs : numpy.ndarray of int, shape (R, d_p)
        MF of each rule on each input it reads (:data:`DONT_CARE` or ``-2 - m`` for NOT
        MF ``m`` in rules of operator ``+ SPECIAL``).
    rule_ops : numpy.ndarray of int, shape (R,)
        Each rule's operator on its memberships, a value of :data:`RULE_OP_CODES`, plus
        :data:`SPECIAL` for a rule with don't-care or NOT antecedents; :data:`NO_FIRE`
        for the last rule of a ``.fis`` file's system.
    log_weights : numpy.ndarray, shape (R,)
        ``log`` of each rule's weight (0 for weight 1, ``-inf`` for 0).
    defuzz : int
        A value of :data:`DEFUZZ_CODES`: the weighted average or the weighted sum.
    term_inputs : numpy.ndarray of int, shape (q,)
        Input of each consequent term, -1 for the constant.
    theta : numpy.ndarray, shape (R, q, k)
        Consequent coefficients of the terms (the outputs' units per input unit).
    """

    family: int
    mf_input: np.ndarray
    premises: np.ndarray
    rule_mfs: np.ndarray
    rule_ops: np.ndarray
    log_weights: np.ndarray
    defuzz: int
    term_inputs: np.ndarray
    theta: np.ndarray

    @property
    def work_size(self) -> int:
        """Length of :func:`anfis_row`'s scratch: MFs plus rules."""
        return int(self.mf_input.shape[0] + self.theta.shape[0])


@row_kernel
def _divide(n: float, d: float) -> float:
    """``n / d`` with IEEE semantics at ``d = 0`` (±inf, or NaN for ``0 / 0``), as numpy divides."""
    if d != 0.0:
        return n / d
    return n * math.copysign(math.inf, d)


@row_kernel
def _minimum(a: float, b: float) -> float:
    """``numpy.minimum`` of two floats: NaN if either is NaN."""
    if a < b:
        return a
    if b <= a:
        return b
    return a + b


@row_kernel
def _maximum(a: float, b: float) -> float:
    """``numpy.maximum`` of two floats: NaN if either is NaN."""
    if a > b:
        return a
    if b >= a:
        return b
    return a + b


@row_kernel
def _gauss(x: float, sigma: float, c: float) -> float:
    """``log μ`` of a Gaussian (gaussmf): ``-½ ((x - c) / σ)²``."""
    z = _divide(x - c, sigma)
    return -0.5 * z * z


@row_kernel
def _bell(x: float, a: float, b: float, c: float) -> float:
    """``log μ`` of a generalised bell (gbellmf): ``-log(1 + |(x - c) / a|^{2b})``."""
    z = abs(_divide(x - c, a))
    return -math.log1p(z ** (2.0 * b))


@row_kernel
def _gauss2(x: float, sigma1: float, c1: float, sigma2: float, c2: float) -> float:
    """``log μ`` of a two-sided Gaussian (gauss2mf): the left flank below ``c1`` plus the right one above ``c2``."""
    left = 0.0
    right = 0.0
    if x < c1:
        z = _divide(x - c1, sigma1)
        left = -0.5 * (z * z)
    if x > c2:
        z = _divide(x - c2, sigma2)
        right = -0.5 * (z * z)
    return left + right


@row_kernel
def _rise(x: float, a: float, b: float) -> float:
    """``(x - a) / (b - a)``; at ``a = b`` (a vertical flank) 1 from ``a`` on, else 0 (membership ``_rise``)."""
    if b != a:
        return (x - a) / (b - a)
    return 1.0 if x >= a else 0.0


@row_kernel
def _fall(x: float, c: float, d: float) -> float:
    """``(d - x) / (d - c)``; at ``c = d`` 1 up to ``d``, else 0 (membership ``_fall``)."""
    if d != c:
        return (d - x) / (d - c)
    return 1.0 if x <= d else 0.0


@row_kernel
def _trapezoid(x: float, a: float, b: float, c: float, d: float) -> float:
    """``log μ`` of a trapezoid (trapmf): ``log max(min((x - a)/(b - a), (d - x)/(d - c), 1), 1e-16)``."""
    rise = _rise(x, a, b)
    fall = _fall(x, c, d)
    return math.log(_maximum(_minimum(_minimum(rise, fall), 1.0), FLOOR))


@row_kernel
def _triangle(x: float, a: float, b: float, c: float) -> float:
    """``log μ`` of a triangle (trimf): ``log max(min((x - a)/(b - a), (c - x)/(c - b)), 1e-16)``."""
    rise = _rise(x, a, b)
    fall = _fall(x, b, c)
    return math.log(_maximum(_minimum(rise, fall), FLOOR))


@row_kernel
def _log(mu: float) -> float:
    """``log μ`` of a membership ``μ >= 0``: ``-inf`` at 0 (membership ``_log``; NaN stays NaN)."""
    if mu > 0.0:
        return math.log(mu)
    return -math.inf if mu == 0.0 else math.nan


@row_kernel
def _log_sigmoid(t: float) -> float:
    """``log(1 / (1 + exp(-t)))``: ``min(t, 0) - log1p(exp(-|t|))`` (membership ``_log_sigmoid``)."""
    return min(t, 0.0) - math.log1p(math.exp(-abs(t))) if t == t else t


@row_kernel
def _z_curve(x: float, a: float, b: float) -> float:
    """MATLAB's zmf (membership ``_z_curve``): 1 to ``a``, two parabolas to 0 at ``b``; a step at ``a >= b``."""
    mid = (a + b) / 2
    if b <= a:
        return 1.0 if x < mid else (0.0 if x >= mid else math.nan)
    if x <= a:
        return 1.0
    if x <= mid:
        return 1 - 2 * ((x - a) / (b - a)) ** 2
    if x < b:
        return 2 * ((x - b) / (b - a)) ** 2
    return 0.0 if x >= b else math.nan


@row_kernel
def _s_curve(x: float, a: float, b: float) -> float:
    """MATLAB's smf (membership ``_s_curve``): 0 to ``a``, two parabolas to 1 at ``b``; a step at ``a >= b``."""
    mid = (a + b) / 2
    if b <= a:
        return 0.0 if x < mid else (1.0 if x >= mid else math.nan)
    if x <= a:
        return 0.0
    if x <= mid:
        return 2 * ((x - a) / (b - a)) ** 2
    if x < b:
        return 1 - 2 * ((x - b) / (b - a)) ** 2
    return 1.0 if x >= b else math.nan


@row_kernel
def _evaluated(code: int, x: float, row: np.ndarray) -> float:
    """``log μ`` of an MF of an evaluated family (sigmf … pimf), ``row = [code, θ…]`` (membership's formulas)."""
    if code == SIG:
        return _log_sigmoid(row[1] * (x - row[2]))
    if code == DSIG:
        first = math.exp(_log_sigmoid(row[1] * (x - row[2])))
        return _log(abs(first - math.exp(_log_sigmoid(row[3] * (x - row[4])))))
    if code == PSIG:
        return _log_sigmoid(row[1] * (x - row[2])) + _log_sigmoid(row[3] * (x - row[4]))
    if code == ZMF:
        return _log(_z_curve(x, row[1], row[2]))
    if code == SMF:
        return _log(_s_curve(x, row[1], row[2]))
    return _log(_s_curve(x, row[1], row[2]) * _z_curve(x, row[3], row[4]))


@kernel
def _membership(code: int, x: float, row: np.ndarray) -> float:
    """``log μ`` of one MF of a mixed system (``row = [code, θ…]``); called, not inlined: only a mixed system
    reaches it, and its 32 inlined call sites doubled every ANFIS block's compile time (86 s against 44 s)."""
    if code == GAUSS:
        return _gauss(x, row[1], row[2])
    if code == GBELL:
        return _bell(x, row[1], row[2], row[3])
    if code == GAUSS2:
        return _gauss2(x, row[1], row[2], row[3], row[4])
    if code == TRAP:
        return _trapezoid(x, row[1], row[2], row[3], row[4])
    if code == TRI:
        return _triangle(x, row[1], row[2], row[3])
    return _evaluated(code, x, row)


@row_kernel
def log_memberships(family: int, x: np.ndarray, mf_input: np.ndarray, premises: np.ndarray, out: np.ndarray) -> None:
    """Layer 1: ``log μ`` of every MF of a family at one input row, into ``out`` (>= M,).

    The formulas of :mod:`adcs_toolbox.anfis.membership`, in the same expressions and
    parameter order (``_gauss``, ``_bell``, ``_gauss2``, ``_trapezoid``, ``_triangle``).
    One loop per family: a branch on the family inside the loop over MFs made the
    inference 3.5x slower.

    Parameters
    ----------
    family : int
        A value of :data:`FAMILY_CODES`, or :data:`MIXED`.
    x : numpy.ndarray, shape (d,)
        The inputs.
    mf_input : numpy.ndarray of int, shape (M,)
        Input read by each MF.
    premises : numpy.ndarray, shape (M, P)
        MF parameters.
    out : numpy.ndarray, shape (>= M,)
        Out: ``log μ`` (dimensionless, <= 0 for valid parameters).
    """
    n = mf_input.shape[0]
    p = premises
    if family == GAUSS:
        for m in range(n):
            out[m] = _gauss(x[mf_input[m]], p[m, 0], p[m, 1])
    elif family == GBELL:
        for m in range(n):
            out[m] = _bell(x[mf_input[m]], p[m, 0], p[m, 1], p[m, 2])
    elif family == GAUSS2:
        for m in range(n):
            out[m] = _gauss2(x[mf_input[m]], p[m, 0], p[m, 1], p[m, 2], p[m, 3])
    elif family == TRAP:
        for m in range(n):
            out[m] = _trapezoid(x[mf_input[m]], p[m, 0], p[m, 1], p[m, 2], p[m, 3])
    elif family == TRI:
        for m in range(n):
            out[m] = _triangle(x[mf_input[m]], p[m, 0], p[m, 1], p[m, 2])
    else:  # MIXED: [code, θ…]
        for m in range(n):
            out[m] = _membership(int(p[m, 0]), x[mf_input[m]], p[m])


@row_kernel
def _log_probor(log_mu: np.ndarray, mfs: np.ndarray) -> float:
    """``log`` of MATLAB's ``probor`` of the memberships ``exp(log_mu[mfs])``: ``p ← p + μ - p μ`` from ``p = 0``.

    Where the largest ``log μ`` is below :data:`LOG_PROBOR_SMALL` the memberships are
    summed by a log-sum-exp instead (``probor = Σ μ (1 - O(μ))``, equal to rounding), so
    that memberships that underflow cannot make the rule's ``log w`` ``-inf``.
    """
    largest = -math.inf
    for j in range(mfs.shape[0]):
        largest = _maximum(largest, log_mu[mfs[j]])
    if largest < LOG_PROBOR_SMALL:
        total = 0.0
        for j in range(mfs.shape[0]):
            total += math.exp(log_mu[mfs[j]] - largest)
        return largest + math.log(total)
    p = 0.0
    for j in range(mfs.shape[0]):
        mu = math.exp(log_mu[mfs[j]])
        p = p + mu - p * mu
    return math.log(p) if p > 0.0 else (-math.inf if p == 0.0 else math.nan)


@row_kernel
def _log_complement(log_mu: float) -> float:
    """``log(1 - μ)`` from ``log μ`` (MATLAB's NOT): ``log(-expm1(log μ))``, ``log1p(-μ)`` for ``μ < 1/2``."""
    if log_mu < -0.6931471805599453:
        return math.log1p(-math.exp(log_mu))
    rest = -math.expm1(log_mu)
    return math.log(rest) if rest > 0.0 else (-math.inf if rest == 0.0 else math.nan)


@row_kernel
def _antecedent(log_mu: np.ndarray, a: int) -> float:
    """``log μ`` of antecedent ``a`` of ``rule_mfs``: MF ``a``, or NOT MF ``-2 - a`` for ``a <= -2``."""
    if a >= 0:
        return log_mu[a]
    return _log_complement(log_mu[-2 - a])


@row_kernel
def _log_special(log_mu: np.ndarray, mfs: np.ndarray, op: int) -> float:
    """``log T`` of a rule with don't-care (skipped: the operator's identity) and NOT antecedents.

    ``prod`` sums the logs, ``min`` / ``max`` take theirs, ``probor`` folds ``a + b - ab``
    (the memberships' log-sum-exp where the largest is below ``e^-700``, as
    :func:`_log_probor`). A rule whose antecedents are all don't-care gives the identity:
    ``log 1 = 0`` for an AND, ``log 0 = -inf`` for an OR.
    """
    if op == PROD or op == MIN:
        total = 0.0 if op == PROD else math.inf
        for j in range(mfs.shape[0]):
            if mfs[j] != DONT_CARE:
                value = _antecedent(log_mu, mfs[j])
                total = total + value if op == PROD else _minimum(total, value)
        return 0.0 if total == math.inf else total
    largest = -math.inf
    for j in range(mfs.shape[0]):
        if mfs[j] != DONT_CARE:
            largest = _maximum(largest, _antecedent(log_mu, mfs[j]))
    if op == MAX or largest == -math.inf or largest != largest:
        return largest
    if largest < LOG_PROBOR_SMALL:
        total = 0.0
        for j in range(mfs.shape[0]):
            if mfs[j] != DONT_CARE:
                total += math.exp(_antecedent(log_mu, mfs[j]) - largest)
        return largest + math.log(total)
    p = 0.0
    for j in range(mfs.shape[0]):
        if mfs[j] != DONT_CARE:
            mu = math.exp(_antecedent(log_mu, mfs[j]))
            p = p + mu - p * mu
    return math.log(p)


@kernel
def log_firing(log_mu: np.ndarray, mfs: np.ndarray, op: int) -> float:
    """Layer 2 of a min-AND or an OR rule: ``log T(μ_{mfs[0]}, μ_{mfs[1]}, …)`` (module docstring, item 2).

    The product (``prod``, a sum of logs) is summed inline by :func:`anfis_row`; the other operators
    call this kernel (compiled once, not inlined with its 15 call sites into every ANFIS block's kernels).

    Parameters
    ----------
    log_mu : numpy.ndarray, shape (>= M,)
        ``log μ`` of every MF (dimensionless).
    mfs : numpy.ndarray of int, shape (d_p,)
        The rule's MFs.
    op : int
        ``MIN``, ``MAX`` or ``PROBOR`` of :data:`RULE_OP_CODES`, or any of them plus
        :data:`SPECIAL` (``mfs`` with don't-care and NOT antecedents).

    Returns
    -------
    float
        ``log w`` of the rule before its weight (dimensionless, <= 0).
    """
    if op >= SPECIAL:
        return _log_special(log_mu, mfs, op - SPECIAL)
    if op == PROBOR:
        return _log_probor(log_mu, mfs)
    total = math.inf if op == MIN else -math.inf
    for j in range(mfs.shape[0]):
        total = _minimum(total, log_mu[mfs[j]]) if op == MIN else _maximum(total, log_mu[mfs[j]])
    return total


@row_kernel
def anfis_row(
    x: np.ndarray,
    family: int,
    mf_input: np.ndarray,
    premises: np.ndarray,
    rule_mfs: np.ndarray,
    rule_ops: np.ndarray,
    log_weights: np.ndarray,
    defuzz: int,
    term_inputs: np.ndarray,
    theta: np.ndarray,
    work: np.ndarray,
    out: np.ndarray,
) -> None:
    """The output of a first- or zero-order Takagi–Sugeno ANFIS for one input row (module docstring).

    Parameters
    ----------
    x : numpy.ndarray, shape (d,)
        The inputs, in the units of the training inputs.
    family : int
        Membership-function family, a value of :data:`FAMILY_CODES` or :data:`MIXED`.
    mf_input : numpy.ndarray of int, shape (M,)
        Input read by each MF.
    premises : numpy.ndarray, shape (M, P)
        MF parameters, in the family's order.
    rule_mfs : numpy.ndarray of int, shape (R, d_p)
        MF of each rule on each input it reads (:class:`InferenceParameters`).
    rule_ops : numpy.ndarray of int, shape (R,)
        Each rule's AND or OR, a value of :data:`RULE_OP_CODES` (``+ SPECIAL``, ``NO_FIRE``).
    log_weights : numpy.ndarray, shape (R,)
        ``log`` of each rule's weight.
    defuzz : int
        A value of :data:`DEFUZZ_CODES`.
    term_inputs : numpy.ndarray of int, shape (q,)
        Input of each consequent term, -1 for the constant.
    theta : numpy.ndarray, shape (R, q, k)
        Consequent coefficients of the terms.
    work : numpy.ndarray, shape (>= M + R,)
        Scratch (overwritten).
    out : numpy.ndarray, shape (k,)
        Out: the outputs, in the units of the training targets.
    """
    n_mfs = mf_input.shape[0]
    n_rules, n_terms, n_out = theta.shape
    log_memberships(family, x, mf_input, premises, work)  # layer 1
    largest = -math.inf
    for r in range(n_rules):  # layer 2
        if rule_ops[r] == PROD:  # inline, not in log_firing: a call and a row view per rule cost 15 % here
            total = 0.0
            for j in range(rule_mfs.shape[1]):
                total += work[rule_mfs[r, j]]
        elif rule_ops[r] == NO_FIRE:  # the last rule of a .fis system: fires where no other does
            total = 0.0 if largest == -math.inf else -math.inf
        else:
            total = log_firing(work, rule_mfs[r], rule_ops[r])
        total += log_weights[r]
        work[n_mfs + r] = total
        largest = max(largest, total)
    shift = 0.0 if defuzz == WTSUM else largest
    norm = 0.0
    for r in range(n_rules):  # layer 3
        w = math.exp(work[n_mfs + r] - shift)
        work[n_mfs + r] = w
        norm += w
    if defuzz == WTSUM:
        norm = 1.0
    for k in range(n_out):
        out[k] = 0.0
    for r in range(n_rules):  # layers 4 and 5
        w_bar = work[n_mfs + r] / norm
        for k in range(n_out):
            f = 0.0
            for i in range(n_terms):
                z = 1.0 if term_inputs[i] < 0 else x[term_inputs[i]]
                f += z * theta[r, i, k]
            out[k] += w_bar * f


@kernel
def anfis_rows(
    x: np.ndarray,
    family: int,
    mf_input: np.ndarray,
    premises: np.ndarray,
    rule_mfs: np.ndarray,
    rule_ops: np.ndarray,
    log_weights: np.ndarray,
    defuzz: int,
    term_inputs: np.ndarray,
    theta: np.ndarray,
    out: np.ndarray,
) -> None:
    """:func:`anfis_row` of every row of ``x`` (n, d) into ``out`` (n, k); one scratch for the call."""
    work = np.empty(mf_input.shape[0] + theta.shape[0])
    for b in range(x.shape[0]):
        anfis_row(
            x[b], family, mf_input, premises, rule_mfs, rule_ops, log_weights, defuzz, term_inputs, theta, work, out[b]
        )


def inference_parameters(structure, premises: np.ndarray, consequents: np.ndarray, no_fire) -> InferenceParameters:
    """A fitted system flattened into the arrays of :func:`anfis_row` (``ANFISRegressor.kernel_parameters``).

    Parameters
    ----------
    structure : object
        The model's rule structure (``ANFISRegressor._structure``: family, MF inputs, rule
        tables, defuzzification, consequent terms).
    premises : numpy.ndarray, shape (M, P)
        MF parameters, in the family's order (``[code, θ…]`` rows for ``MIXED``).
    consequents : numpy.ndarray
        The model's consequents, all terms (``consequents_``).
    no_fire : numpy.ndarray of shape (k,) or None
        The output where no rule fires (a model read from a ``.fis`` file: the middle of each
        output's ``Range``); None for a fitted model.

    Returns
    -------
    InferenceParameters
        Fresh C-contiguous arrays (int64 indices, float64 values); with ``no_fire``, one rule
        more, last: the ``NO_FIRE`` rule with ``no_fire`` as its constant.
    """
    rule_mfs, rule_ops, log_weights = structure.rule_mfs, structure.rule_ops, structure.log_weights
    theta = consequents[:, structure.terms]
    terms = structure.term_inputs()
    if no_fire is not None and np.any(terms == -1):  # the "no rule fired" rule: a constant, last
        rule_mfs = np.vstack((rule_mfs, np.full((1, rule_mfs.shape[1]), DONT_CARE)))
        rule_ops, log_weights = np.append(rule_ops, NO_FIRE), np.append(log_weights, 0.0)
        extra = np.zeros((1,) + theta.shape[1:])
        extra[0, np.flatnonzero(terms == -1)[0]] = no_fire
        theta = np.concatenate((theta, extra))
    return InferenceParameters(
        FAMILY_CODES.get(structure.family.name, MIXED),
        np.array(structure.mf_input, dtype=np.int64, order="C"),
        np.array(premises, dtype=np.float64, order="C"),
        np.array(rule_mfs, dtype=np.int64, order="C"),
        np.array(rule_ops, dtype=np.int64, order="C"),
        np.array(log_weights, dtype=np.float64, order="C"),
        structure.defuzz_code,
        np.array(terms, dtype=np.int64, order="C"),
        np.array(theta, dtype=np.float64, order="C"),
    )
