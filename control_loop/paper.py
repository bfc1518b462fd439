"""The numbers Colón et al. (COBEM 2013) print, exactly as printed, typos included.

Only data: the reproduction and the comparison are in ``control_loop.design``. The printed
text strings are kept beside the values because "matches to the printed digits" depends on how
many digits were printed.
"""
from __future__ import annotations

import numpy as np

#: Sampling period of the paper's digital controller (section 4), s.
TS_S = 0.05

#: Eq. 35, continuous state matrix for ``[x', x'dot, alpha, alphadot]``.
A_PAPER = np.array([
    [0.0, 1.0, 0.0, 0.0],
    [-0.0342, 0.0, 6.592, 0.031],
    [0.0, 0.0, 0.0, 1.0],
    [18.898, 0.0, -0.344, -1.713],
])

#: Eq. 35, input matrix (input: belt force u, N), shape (4, 1).
B_PAPER = np.array([[0.0], [-0.0633], [0.0], [3.4960]])

#: Eq. 36 prints ``C = [1 0 0]`` (three entries for four states); the output is the ball
#: position, so the four-entry form of eq. 38 is used. Shape (1, 4).
C_PAPER = np.array([[1.0, 0.0, 0.0, 0.0]])

#: Eq. 37 as printed (text), zero-order hold at TS_S.
AD_PAPER_TEXT = (
    ("1", "0.05", "0.008239", "0.0001721"),
    ("0.001542", "1", "0.3295", "0.009494"),
    ("0.02296", "0.0003854", "0.9996", "0.04791"),
    ("0.9054", "0.02296", "-0.01394", "0.9176"),
)
#: Eq. 37 as printed; ``Bd[2] = -0.004247`` is a sign typo (zero-order hold gives +0.004247).
BD_PAPER_TEXT = ("-7.101e-005", "-0.002563", "-0.004247", "0.1675")

#: Eq. 37, discrete state matrix, shape (4, 4).
AD_PAPER = np.array([[float(s) for s in row] for row in AD_PAPER_TEXT])
#: Eq. 37, discrete input matrix as printed (with the Bd[2] sign typo), shape (4, 1).
BD_PAPER = np.array([[float(s)] for s in BD_PAPER_TEXT])
#: Index of the printed entry of Bd whose sign is wrong.
BD_TYPO_INDEX = 2

#: Discrete open-loop eigenvalues as printed (section 4).
EIGENVALUES_D_PAPER = np.array([1.1601, 0.9654 + 0.1601j, 0.9654 - 0.1601j, 0.8262])

#: Desired discrete closed-loop poles as printed (section 5.1).
POLES_PAPER = np.array([0.9512, 0.7788, 0.4724, 0.4724])
#: The continuous poles they come from, rad/s: ``POLES_PAPER = exp(TS_S * POLES_C_PAPER)``.
POLES_C_PAPER = np.array([-1.0, -5.0, -15.0, -15.0])
#: ``exp(TS_S * POLES_C_PAPER)`` unrounded.
POLES_PAPER_EXACT = np.exp(TS_S * POLES_C_PAPER)

#: State-feedback gains as printed (section 5.1), ``u = -K x``, shape (1, 4).
K_PAPER = np.array([[27.170, 29.82, 58.78, 6.39]])

#: Section 4 parameter list, with ``I_w`` printed as the garbled "0.5m".
PARAMETERS_TEXT = ("m = 0.27 kg, M = 1.122 kg, l = 0.49 m, r = 0.018 m, R = 0.02 m, "
                   "b = 1.0 Ns/m, I_w = 0.5m, k = 0.001 N/m, g = 9.8 m/s^2")


def printed_half_ulp(text: str) -> float:
    """Half a unit in the last printed digit, reading ``"1"`` and ``"0.05"`` as 4 significant.

    The paper prints 4 significant digits (MATLAB ``format short g``), which drops trailing
    zeros: ``1`` stands for 1.000 and ``0.05`` for 0.05000. The tolerance of a printed value is
    therefore half a unit in its 4th significant digit.

    Parameters
    ----------
    text : str
        A printed number, e.g. ``"0.0001721"`` or ``"-7.101e-005"``.

    Returns
    -------
    float
        ``0.5 * 10**(floor(log10|v|) - 3)``.
    """
    value = abs(float(text))
    if value == 0.0:
        return 0.0
    return 0.5 * 10.0 ** (np.floor(np.log10(value)) - 3)
