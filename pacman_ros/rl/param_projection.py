"""Task parameters projected onto the span of the training tasks' parameters, for the networks' inputs.

A text embedding is thousands of numbers (Phi-3: 3072) for a few dozen tasks, so the first layer of every
actor and critic multiplies thousands of inputs that span at most n_tasks directions: on MT50 that made
one K=3 update 9x slower than with 30 inputs. With ``SACConfig.project_params`` the learner feeds its
networks the coordinates of each normalised parameter vector on an orthonormal basis B (param_dim x r,
r <= n_tasks) of the table's rows, which loses nothing for the tasks it trains on.

Checkpoints do not change: a saved first layer has the full param_dim rows, B @ W_p, so that x @ W is the
same for every input in the span; inference, ONNX export and the nodes never know. The part of a held-out
task's parameters outside the span is dropped (B B^T p), which is what the trained layer sees of it.
Loading a checkpoint back takes W_p = B^T W, exact for a checkpoint saved with the same basis.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

RANK_TOL = 1e-6  # singular values below this fraction of the largest are the table's rounding, not a direction


def principal_basis(table: np.ndarray) -> np.ndarray:
    """An orthonormal basis (param_dim, r) of the row space of ``table`` (n_tasks, param_dim, normalised).

    The same table gives the same basis on any machine to rounding: each column's sign is fixed so that its
    largest-magnitude entry is positive (SVD leaves the sign free), which a resume elsewhere relies on.
    """
    table = np.asarray(table, dtype=np.float64)
    if table.size == 0:  # no task parameters, or no tasks: nothing to span
        return np.zeros((table.shape[1], 0))
    _, s, vt = np.linalg.svd(table, full_matrices=False)
    basis = vt[s > RANK_TOL * s.max()].T  # an all-zero table keeps no direction
    return basis * np.sign(basis[np.abs(basis).argmax(0), np.arange(basis.shape[1])])  # a unit column: never 0


def first_layer_names(tensors: Mapping[str, np.ndarray]) -> list[str]:
    """The checkpoint tensors whose rows are the network input (observation, task parameters[, action])."""
    names = ["actor.hidden.0.weight"]
    names += [f"train.{net}.{q}.0.weight" for net in ("critic", "target") for q in (0, 1)]
    return [n for n in names if n in tensors]


def _map_param_rows(
    tensors: Mapping[str, np.ndarray], obs_dim: int, rows: int, transform: Callable[[np.ndarray], np.ndarray]
) -> dict[str, np.ndarray]:
    """``tensors`` with the ``rows`` task-parameter rows of every first layer (after the observation's)
    replaced by ``transform`` of them, computed in float64."""
    out = dict(tensors)
    for name in first_layer_names(tensors):
        w = np.asarray(tensors[name], dtype=np.float64)
        params = transform(w[obs_dim : obs_dim + rows])
        out[name] = np.concatenate([w[:obs_dim], params, w[obs_dim + rows :]]).astype(np.float32)
    return out


def fold(tensors: Mapping[str, np.ndarray], basis: np.ndarray, obs_dim: int) -> dict[str, np.ndarray]:
    """Member tensors of a projecting learner -> checkpoint tensors: the r projected rows become B @ W_p."""
    return _map_param_rows(tensors, obs_dim, basis.shape[1], lambda w_p: basis @ w_p)


def unfold(tensors: Mapping[str, np.ndarray], basis: np.ndarray, obs_dim: int) -> dict[str, np.ndarray]:
    """Checkpoint tensors -> a projecting learner's: the param_dim rows become W_p = B^T W."""
    return _map_param_rows(tensors, obs_dim, basis.shape[0], lambda w: basis.T @ w)
