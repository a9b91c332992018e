"""A TorchScript policy file (Isaac Lab's and RSL-RL's ``policy.pt``: ``torch.jit.save`` of an actor) as ONNX, for
pacman-import.

The file is read with ``torch.jit.load`` and nothing else: a TorchScript archive holds the module's code as
TorchScript source, which torch compiles, and its tensors, which TorchScript's own unpickler restores. That
unpickler builds tensors and TorchScript types only and imports no Python object, unlike ``torch.load`` and
``pickle.load`` (which this project never calls on a file from disk). The code still runs when the module is
called: import only files you would run. The module is converted with torch.onnx.export (the TorchScript exporter,
one input ``obs`` of the member's width and one output ``actions``, the batch dimension symbolic), and the ONNX graph
must give the module's own actions on random observations within 1e-5.

A module that keeps a recurrent state inside itself (RSL-RL's ``as_jit`` of an LSTM or GRU writes its hidden state
into a buffer at every call) is refused: its export would hold the state as a constant. Export such a policy with
its state as inputs and outputs (RSL-RL's ``as_onnx``), which pacman-import runs as a recurrent member.

torch is the training extra's; where it is not installed the file is refused with the command that installs it.
"""

from __future__ import annotations

import importlib.util
import io
import warnings
from typing import TYPE_CHECKING

import numpy as np
import onnxruntime

from pacman_ros.policy.onnx_member import OnnxMemberError
from pacman_ros.tools.extras import missing

if TYPE_CHECKING:
    import torch

PARITY = 1e-5  # of the ONNX graph's actions against the module's, float32
CHECK_ROWS = 16


def torchscript_to_onnx(data: bytes, where: str, width: int) -> bytes:
    """The ONNX bytes of the TorchScript actor ``data`` (the bytes of file ``where``), taking observations of
    ``width``; OnnxMemberError naming the file where torch is missing, the bytes are not TorchScript, or the module
    cannot be one member."""
    absent = missing("train") or ([] if importlib.util.find_spec("torch") else ["torch"])
    if absent:
        raise OnnxMemberError(
            f"{where}: a TorchScript policy is converted to ONNX by torch, which this install lacks "
            f"(missing {', '.join(absent)}): pip install 'pacman-ros[train]', or export the policy to ONNX"
        )
    import torch

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)  # torch 2.10+ points to torch.export
            module = torch.jit.load(io.BytesIO(data), map_location="cpu")  # TorchScript only: never torch.load
    except Exception as err:  # torch raises RuntimeError and others on what is not a TorchScript archive
        raise OnnxMemberError(f"{where}: not a TorchScript archive: {str(err).splitlines()[0]}") from None
    module.eval()
    rng = np.random.default_rng(0)
    probe = torch.tensor(rng.normal(size=(1, width)), dtype=torch.float32)
    rows = torch.tensor(rng.normal(size=(CHECK_ROWS, width)), dtype=torch.float32)
    try:
        with torch.no_grad():
            first, second = _actions(module(probe)), _actions(module(probe))
            if not torch.equal(first, second):
                raise OnnxMemberError(
                    f"{where}: the module answers one observation differently the second time: it keeps a "
                    "recurrent state inside (RSL-RL's as_jit of an LSTM or GRU). Export it with its state as "
                    "inputs and outputs (RSL-RL's as_onnx, docs/import.md) instead"
                )
            expected = np.concatenate([_actions(module(rows[i : i + 1])).numpy() for i in range(CHECK_ROWS)])
            buffer = io.BytesIO()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the TorchScript exporter's deprecation notice
                torch.onnx.export(
                    module,
                    (probe,),
                    buffer,  # type: ignore[arg-type]  # the TorchScript exporter writes to a file object too
                    dynamo=False,  # a ScriptModule goes through the TorchScript exporter
                    input_names=["obs"],
                    output_names=["actions"],
                    dynamic_axes={"obs": {0: "batch"}, "actions": {0: "batch"}},
                    opset_version=17,
                )
    except OnnxMemberError:
        raise
    except Exception as err:  # a module that cannot take (1, width), or that the exporter cannot convert
        line = str(err).strip().splitlines()
        raise OnnxMemberError(
            f"{where}: the TorchScript module cannot act on (1, {width}) observations or be converted to ONNX: "
            f"{line[0] if line else type(err).__name__}"
        ) from None
    onnx_bytes = buffer.getvalue()
    session = onnxruntime.InferenceSession(onnx_bytes, providers=["CPUExecutionProvider"])
    got = np.concatenate([session.run(None, {"obs": rows[i : i + 1].numpy()})[0] for i in range(CHECK_ROWS)])
    gap = float(np.max(np.abs(got - expected))) if got.shape == expected.shape else float("inf")
    if not gap <= PARITY:
        raise OnnxMemberError(f"{where}: the ONNX conversion differs from the module by {gap:g} (> {PARITY:g})")
    return onnx_bytes


def _actions(answer: object) -> torch.Tensor:
    """The actions of what the module answered: the tensor, or a tuple's first."""
    return answer[0] if isinstance(answer, (tuple, list)) else answer  # type: ignore[return-value]
