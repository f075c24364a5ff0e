"""Central differences of a system's residual, the reference its Jacobians are tested
against (tests/test_pinned.py, tests/test_sliding_asymmetric.py)."""

import numpy as np


def central_jacobian(system, y, rel_step=1e-6):
    """dF/dy by central differences, step rel_step * max(1, |y_j|) per column."""
    J = np.zeros((len(system.evaluate(list(y)).residual), len(y)))
    for j in range(len(y)):
        h = rel_step * max(1, abs(y[j]))
        up, down = list(y), list(y)
        up[j] += h
        down[j] -= h
        J[:, j] = (np.array(system.evaluate(up).residual) -
                   np.array(system.evaluate(down).residual)) / (2 * h)
    return J
