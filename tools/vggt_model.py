"""The tiny VGGT-like test graph, vggt_orbit.onnx (called from tools/make_onnx_models.py).

It has the tensor names, ranks and dtypes of the public VGGT export (akretz/vggt-onnx): input
`input_images` S×3×H×W float in [0, 1]; outputs `pose_enc` 1×S×9, `depth` 1×S×H×W×1,
`depth_conf` 1×S×H×W, `world_points` 1×S×H×W×3, `world_points_conf` 1×S×H×W. Like
pi3_orbit.onnx it reads each frame's index from its red channel (red = index / 255) and answers
from the true orbit, in VGGT's conventions:

- the world is the chunk's first camera (OpenCV axes), scaled by a random factor chosen by that
  frame's index (VGGT's normalised scale), so every chunk lives in its own frame;
- `pose_enc` is translation, quaternion (x y z w) and field of view (h, w, radians) of each
  frame's world-to-camera extrinsic [R|t] in that world (VGGT's `extri_intri_to_pose_encoding`);
- `world_points` are the ground points z = 0 under every pixel (pinhole, principal point at the
  centre, pixel centres at +0.5) in that world, `depth` their z in each camera;
- the confidences are VGGT's `1 + exp(x)` of a smooth pattern x = 2·sin(...), so at least 1.
"""

import math

import numpy as np
from onnx import TensorProto, helper
from onnx_nodes import const, f32, i64, pixel_rays

VGGT_SEED = 20250728





def mat_to_quat_xyzw(r):
    """Unit quaternion (x, y, z, w), w >= 0, of a rotation matrix."""
    w = math.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2.0
    x = math.sqrt(max(0.0, 1.0 + r[0, 0] - r[1, 1] - r[2, 2])) / 2.0
    y = math.sqrt(max(0.0, 1.0 - r[0, 0] + r[1, 1] - r[2, 2])) / 2.0
    z = math.sqrt(max(0.0, 1.0 - r[0, 0] - r[1, 1] + r[2, 2])) / 2.0
    x = math.copysign(x, r[2, 1] - r[1, 2])
    y = math.copysign(y, r[0, 2] - r[2, 0])
    z = math.copysign(z, r[1, 0] - r[0, 1])
    q = np.array([x, y, z, w])
    return q / np.linalg.norm(q)


def left_matrix_xyzw(a):
    """L(a) with a ⊗ b = L(a) · b, quaternions as (x, y, z, w) (Hamilton product)."""
    x, y, z, w = a
    return np.array(
        [
            [w, -z, y, x],
            [z, w, -x, y],
            [-y, x, w, z],
            [-x, -y, -z, w],
        ]
    )


def vggt_model(poses, fov_vertical_deg, opset, producer):
    """poses: N×4×4 camera-to-world (ENU, OpenCV axes)."""
    rng = np.random.default_rng(VGGT_SEED)
    frames = len(poses)
    scales = np.exp(rng.uniform(math.log(0.2), math.log(5.0), size=frames))
    rot = poses[:, :3, :3]
    centre = poses[:, :3, 3]
    # q(R_i^T), the world-to-camera rotation of frame i, and its conjugate q(R_i).
    q_wc = np.array([mat_to_quat_xyzw(r.T) for r in rot])
    left = np.array([left_matrix_xyzw(q) for q in q_wc])
    conj = q_wc * np.array([-1.0, -1.0, -1.0, 1.0])
    k = 1.0 / (2.0 * math.tan(math.radians(fov_vertical_deg) / 2.0))
    n = helper.make_node
    nodes = [
        const("rot_table", rot.astype(np.float32)),
        const("centre_table", centre.astype(np.float32)),
        const("left_table", left.astype(np.float32)),
        const("conj_table", conj.astype(np.float32)),
        const("scale_table", scales.astype(np.float32)),
        const("i0", i64(0)),
        const("i1", i64(1)),
        const("i2", i64(2)),
        const("i3", i64(3)),
        const("ax0", i64([0])),
        const("ax1", i64([1])),
        const("axm1", i64([-1])),
        const("half", f32(0.5)),
        const("one", f32(1.0)),
        const("two", f32(2.0)),
        const("k", f32(k)),
        const("levels", f32(255.0)),
        # Image size and each pixel centre's ray in the camera (z = 1).
        n("Shape", ["input_images"], ["shape"]),
        n("Gather", ["shape", "i0"], ["S"]),
        n("Gather", ["shape", "i2"], ["H"]),
        n("Gather", ["shape", "i3"], ["W"]),
        *pixel_rays(),
        n("Unsqueeze", ["S", "ax0"], ["S1"]),
        const("flat_shape", i64([1, -1, 3])),
        n("Reshape", ["dirs_cam", "flat_shape"], ["dirs_flat"]),
        # Frame index from the red channel, the chunk's first frame.
        n("Gather", ["input_images", "i0"], ["red"], axis=1),
        n("ReduceMean", ["red"], ["red_mean"], axes=[1, 2], keepdims=0),
        n("Mul", ["red_mean", "levels"], ["red_levels"]),
        n("Round", ["red_levels"], ["index_f"]),
        n("Cast", ["index_f"], ["index"], to=TensorProto.INT64),
        n("Gather", ["index", "i0"], ["first"], axis=0),
        # True poses and the ray-plane intersection, ENU.
        n("Gather", ["rot_table", "index"], ["rot"], axis=0),
        n("Gather", ["centre_table", "index"], ["centre"], axis=0),
        n("Transpose", ["rot"], ["rot_t"], perm=[0, 2, 1]),
        n("MatMul", ["dirs_flat", "rot_t"], ["dirs_world"]),
        n("Gather", ["dirs_world", "i2"], ["dz"], axis=2),
        n("Gather", ["centre", "i2"], ["cz"], axis=1),
        n("Unsqueeze", ["cz", "axm1"], ["cz1"]),
        n("Neg", ["cz1"], ["neg_cz"]),
        n("Div", ["neg_cz", "dz"], ["lam"]),
        n("Unsqueeze", ["lam", "axm1"], ["lam1"]),
        n("Mul", ["lam1", "dirs_world"], ["offset"]),
        n("Unsqueeze", ["centre", "ax1"], ["centre1"]),
        n("Add", ["centre1", "offset"], ["ground"]),
        # The chunk's world: the first camera's frame, scaled.
        n("Gather", ["rot_table", "first"], ["rot_f"], axis=0),
        n("Gather", ["centre_table", "first"], ["centre_f"], axis=0),
        n("Gather", ["scale_table", "first"], ["s"], axis=0),
        n("Sub", ["ground", "centre_f"], ["rel"]),
        n("MatMul", ["rel", "rot_f"], ["in_first"]),
        n("Mul", ["in_first", "s"], ["wp_flat"]),
        const("three", i64([3])),
        const("b1", i64([1])),
        n("Concat", ["b1", "S1", "H1", "W1", "three"], ["wp_shape"], axis=0),
        n("Reshape", ["wp_flat", "wp_shape"], ["world_points"]),
        n("Mul", ["lam", "s"], ["depth_flat"]),
        n("Concat", ["b1", "S1", "H1", "W1", "b1"], ["depth_shape"], axis=0),
        n("Reshape", ["depth_flat", "depth_shape"], ["depth"]),
        # pose_enc: t = s·R_iᵀ(c_f − c_i), q = q(R_iᵀ) ⊗ q(R_f), fields of view.
        n("Sub", ["centre_f", "centre"], ["dc"]),
        n("Unsqueeze", ["dc", "ax1"], ["dc1"]),
        n("MatMul", ["dc1", "rot"], ["t_row"]),
        n("Squeeze", ["t_row", "ax1"], ["t_m"]),
        n("Mul", ["t_m", "s"], ["t"]),
        n("Gather", ["left_table", "index"], ["left"], axis=0),
        n("Gather", ["conj_table", "first"], ["conj_f"], axis=0),
        n("Unsqueeze", ["conj_f", "axm1"], ["conj_col"]),
        n("MatMul", ["left", "conj_col"], ["q_col"]),
        n("Squeeze", ["q_col", "axm1"], ["q"]),
        n("Div", ["half", "k"], ["tan_h"]),
        n("Atan", ["tan_h"], ["half_fov_h"]),
        n("Mul", ["half_fov_h", "two"], ["fov_h"]),
        n("Div", ["cx", "f"], ["tan_w"]),
        n("Atan", ["tan_w"], ["half_fov_w"]),
        n("Mul", ["half_fov_w", "two"], ["fov_w"]),
        n("Unsqueeze", ["fov_h", "ax0"], ["fov_h1"]),
        n("Unsqueeze", ["fov_w", "ax0"], ["fov_w1"]),
        n("Concat", ["fov_h1", "fov_w1"], ["fov"], axis=0),
        n("Unsqueeze", ["fov", "ax0"], ["fov_row"]),
        n("Concat", ["S1", "b1"], ["s_one"], axis=0),
        n("Tile", ["fov_row", "s_one"], ["fov_s"]),
        n("Concat", ["t", "q", "fov_s"], ["enc"], axis=1),
        n("Unsqueeze", ["enc", "ax0"], ["pose_enc"]),
        # Confidences 1 + exp(2·sin(0.37·u + 0.23·v + 0.1·index)).
        const("cu", f32(0.37)),
        const("cv", f32(0.23)),
        const("ci", f32(0.1)),
        n("Mul", ["X", "f"], ["Xpx"]),
        n("Mul", ["Y", "f"], ["Ypx"]),
        n("Mul", ["Xpx", "cu"], ["pu"]),
        n("Mul", ["Ypx", "cv"], ["pv"]),
        n("Add", ["pu", "pv"], ["puv"]),
        n("Mul", ["index_f", "ci"], ["pi"]),
        const("ax12", i64([1, 2])),
        n("Unsqueeze", ["pi", "ax12"], ["pi1"]),
        n("Add", ["puv", "pi1"], ["phase"]),
        n("Sin", ["phase"], ["wave"]),
        n("Mul", ["wave", "two"], ["wave2"]),
        n("Exp", ["wave2"], ["e"]),
        n("Add", ["e", "one"], ["conf3"]),
        n("Unsqueeze", ["conf3", "ax0"], ["world_points_conf"]),
        n("Identity", ["world_points_conf"], ["depth_conf"]),
    ]
    graph = helper.make_graph(
        nodes,
        "vggt_orbit",
        [helper.make_tensor_value_info("input_images", TensorProto.FLOAT, ["S", 3, "H", "W"])],
        [
            helper.make_tensor_value_info("pose_enc", TensorProto.FLOAT, [1, "S", 9]),
            helper.make_tensor_value_info("depth", TensorProto.FLOAT, [1, "S", "H", "W", 1]),
            helper.make_tensor_value_info("depth_conf", TensorProto.FLOAT, [1, "S", "H", "W"]),
            helper.make_tensor_value_info(
                "world_points", TensorProto.FLOAT, [1, "S", "H", "W", 3]
            ),
            helper.make_tensor_value_info(
                "world_points_conf", TensorProto.FLOAT, [1, "S", "H", "W"]
            ),
        ],
    )
    return helper.make_model(
        graph, opset_imports=[helper.make_opsetid("", opset)], producer_name=producer
    )
