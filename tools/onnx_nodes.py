"""Node helpers shared by the test-graph builders (make_onnx_models.py, vggt_model.py,
sam_models.py): constants, and each pixel centre's camera ray."""

import numpy as np
from onnx import TensorProto, helper, numpy_helper

n = helper.make_node


def const(name, array):
    return n("Constant", [], [name], value=numpy_helper.from_array(array, name))


def i64(values):
    return np.array(values, dtype=np.int64)


def f32(values):
    return np.array(values, dtype=np.float32)


def pixel_rays():
    """Nodes: the image height H and width W (int64 scalars) -> dirs_cam, H x W x 3, each pixel
    centre's ray in the camera (x right, y down, z = 1) for a vertical focal length k * H and the
    principal point at the image centre. Also names Hf, Wf and hw (the H, W shape). Needs the
    constants i0, i1, half, one, k, ax0, ax1 and axm1."""
    return [
        n("Cast", ["H"], ["Hf"], to=TensorProto.FLOAT),
        n("Cast", ["W"], ["Wf"], to=TensorProto.FLOAT),
        n("Range", ["i0", "W", "i1"], ["u_i"]),
        n("Range", ["i0", "H", "i1"], ["v_i"]),
        n("Cast", ["u_i"], ["u_f"], to=TensorProto.FLOAT),
        n("Cast", ["v_i"], ["v_f"], to=TensorProto.FLOAT),
        n("Add", ["u_f", "half"], ["u"]),
        n("Add", ["v_f", "half"], ["v"]),
        n("Mul", ["Hf", "k"], ["f"]),
        n("Mul", ["Wf", "half"], ["cx"]),
        n("Mul", ["Hf", "half"], ["cy"]),
        n("Sub", ["u", "cx"], ["du"]),
        n("Sub", ["v", "cy"], ["dv"]),
        n("Div", ["du", "f"], ["xn"]),
        n("Div", ["dv", "f"], ["yn"]),
        n("Unsqueeze", ["H", "ax0"], ["H1"]),
        n("Unsqueeze", ["W", "ax0"], ["W1"]),
        n("Concat", ["H1", "W1"], ["hw"], axis=0),
        n("Unsqueeze", ["xn", "ax0"], ["xn_row"]),
        n("Unsqueeze", ["yn", "ax1"], ["yn_col"]),
        n("Expand", ["xn_row", "hw"], ["X"]),
        n("Expand", ["yn_col", "hw"], ["Y"]),
        n("Expand", ["one", "hw"], ["Z"]),
        n("Unsqueeze", ["X", "axm1"], ["X1"]),
        n("Unsqueeze", ["Y", "axm1"], ["Y1"]),
        n("Unsqueeze", ["Z", "axm1"], ["Z1"]),
        n("Concat", ["X1", "Y1", "Z1"], ["dirs_cam"], axis=-1),
    ]
